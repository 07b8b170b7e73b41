#include "planner/search/contact_extender.h"

#include "models/error.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cmg {

const char* to_string(ExtendConfig::Retraction r) {
  switch (r) {
    case ExtendConfig::Retraction::kProjection:
      return "projection";
    case ExtendConfig::Retraction::kAdam:
      return "adam";
    case ExtendConfig::Retraction::kGaussNewtonAdam:
      return "gauss-newton-adam";
    default:
      return "gauss-newton";
  }
}

ExtendConfig::Retraction parse_retraction(const std::string& name) {
  if (name == "gauss-newton") return ExtendConfig::Retraction::kGaussNewton;
  if (name == "projection") return ExtendConfig::Retraction::kProjection;
  if (name == "adam") return ExtendConfig::Retraction::kAdam;
  if (name == "gauss-newton-adam") return ExtendConfig::Retraction::kGaussNewtonAdam;
  throw InputError(
      "--retraction must be gauss-newton, projection, adam or gauss-newton-adam, got \"" + name +
      "\"");
}

void ExtendStats::add(const ExtendStats& o) {
  extensions += o.extensions;
  steps += o.steps;
  contact_steps += o.contact_steps;
  retractions += o.retractions;
  retraction_failures += o.retraction_failures;
  deep_nodes += o.deep_nodes;
  section_searches += o.section_searches;
  section_rescues += o.section_rescues;
  adam_rescues += o.adam_rescues;
  equality_rescues += o.equality_rescues;
  edge_failures += o.edge_failures;
  eager_edges += o.eager_edges;
  edges.edges += o.edges.edges;
  edges.checks += o.edges.checks;
  oracle_queries += o.oracle_queries;
  oracle_spheres += o.oracle_spheres;
  oracle_points += o.oracle_points;
  oracle_reused_points += o.oracle_reused_points;
}

// The least-norm dq with d_i + J_i dq >= target for every contact (a QP in 6 unknowns), by
// Hildreth's method: coordinate ascent on the dual, dq = sum lambda_i J_i, lambda >= 0. Rows of
// samples already above the target only become active if the correction would push them in.
// Sets `feasible` when the sweeps converged. On an infeasible system the result is capped at
// 4x the deepest violation, so a failed retraction cannot throw q far away.
Config least_norm_correction(const std::vector<Contact>& contacts, double target, bool& feasible,
                             int sweeps) {
  const std::size_t n = contacts.size();
  feasible = true;
  double deepest = 0.0;
  for (const auto& c : contacts) deepest = std::max(deepest, target - c.distance);
  if (deepest <= 0.0) return Config::Zero();
  // Thread-local scratch: retractions run inside the parallel extension loop.
  thread_local std::vector<double> lambda, norm2;
  lambda.assign(n, 0.0);
  norm2.resize(n);
  for (std::size_t i = 0; i < n; ++i) norm2[i] = std::max(1e-12, contacts[i].row.squaredNorm());
  Config dq = Config::Zero();
  feasible = false;
  for (int sweep = 0; sweep < sweeps && !feasible; ++sweep) {
    double worst = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
      const ConstraintRow& row = contacts[i].row;
      const double violation = target - contacts[i].distance - row.dot(dq);  // > 0: violated
      const double next = std::max(0.0, lambda[i] + violation / norm2[i]);
      if (next != lambda[i]) {
        dq += (next - lambda[i]) * row;
        lambda[i] = next;
      }
      worst = std::max(worst, violation);
    }
    feasible = worst < 1e-7;
  }
  const double cap = 4.0 * deepest, len = dq.norm();
  if (len > cap) dq *= cap / len;
  return dq;
}

namespace {

// Projection of v onto the null space of the given rows (least squares).
Config project_out(const Config& v, const std::vector<const ConstraintRow*>& rows) {
  if (rows.empty()) return v;
  Eigen::Matrix<double, Eigen::Dynamic, 6> n(rows.size(), 6);
  for (std::size_t i = 0; i < rows.size(); ++i) n.row(i) = rows[i]->transpose();
  const Eigen::MatrixXd gram = n * n.transpose();
  const Eigen::VectorXd lambda = gram.completeOrthogonalDecomposition().solve(n * v);
  return v - n.transpose() * lambda;
}

// Damped Gauss-Newton on the penetrating samples: J dq = target - d, minimum norm. Zero when no
// forward sample penetrates.
Config gauss_newton_step(const std::vector<Contact>& contacts, double target) {
  Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Identity() * 1e-6;
  Config jtr = Config::Zero();
  int penetrating = 0;
  for (const auto& c : contacts) {
    if (!(c.distance < 0.0f)) continue;
    ++penetrating;
    jtj += c.row * c.row.transpose();
    jtr += c.row * (target - c.distance);
  }
  if (penetrating == 0) return Config::Zero();
  return jtj.ldlt().solve(jtr);
}

// Projection retraction: aim halfway between contact and the acceptance threshold; a tunnel
// too tight for that gets a target just inside the threshold instead.
Config projection_step(const std::vector<Contact>& contacts, double accept) {
  bool feasible = false;
  const Config dq = least_norm_correction(contacts, 0.5 * accept, feasible);
  if (feasible) return dq;
  return least_norm_correction(contacts, 0.95 * accept, feasible);
}

// TR-RRT's retraction (tr-rrt-notes.md 2.4): Adam on L(q) = sum over the contacts of d^2, which
// pulls every contact sample onto the surface from either side, learning rate = the allowed
// penetration, at most 50 steps. Kept as the baseline the Gauss-Newton step is measured against.
constexpr int kAdamSteps = 50;
struct AdamState {
  Config m = Config::Zero(), v = Config::Zero();
  int t = 0;
};
Config adam_step(const std::vector<Contact>& contacts, double lr, AdamState& s) {
  constexpr double kBeta1 = 0.9, kBeta2 = 0.999, kEpsilon = 1e-8;
  Config g = Config::Zero();
  for (const auto& c : contacts) g += 2.0 * c.distance * c.row;
  if (g.isZero(0.0)) return Config::Zero();
  ++s.t;
  s.m = kBeta1 * s.m + (1 - kBeta1) * g;
  s.v = kBeta2 * s.v + (1 - kBeta2) * g.cwiseAbs2();
  const Config m_hat = s.m / (1 - std::pow(kBeta1, s.t));
  const Config v_hat = s.v / (1 - std::pow(kBeta2, s.t));
  return -lr * m_hat.cwiseQuotient((v_hat.cwiseSqrt().array() + kEpsilon).matrix());
}

// Orthonormal basis whose columns 1-5 span the complement of `direction` (column 0 is along it):
// the Q of [direction | I].
Eigen::Matrix<double, 6, 6> cross_section_basis(const Config& direction) {
  Eigen::Matrix<double, 6, 7> m;
  m.col(0) = direction.normalized();
  m.rightCols<6>().setIdentity();
  return Eigen::HouseholderQR<Eigen::Matrix<double, 6, 7>>(m).householderQ();
}

}  // namespace

Config ContactExtender::project(const Config& direction, ExtendWorkspace& ws,
                                bool tangent_cone) const {
  if (ws.contacts.empty()) return direction;
  if (config_.clustering == ContactClustering::kKMeans)
    cluster_kmeans(ws.contacts, ws.clusters);
  else
    cluster_greedy(ws.contacts, config_.max_clusters, config_.cluster_cosine, ws.clusters);
  if (!tangent_cone) {
    std::vector<const ConstraintRow*> all;
    for (const auto& r : ws.clusters) all.push_back(&r);
    return project_out(direction, all);
  }
  // Tangent cone: add the most violated constraint (row . d < 0 pushes into the part) to the
  // active set and project again, until no clustered constraint is violated.
  std::vector<const ConstraintRow*> active;
  Config d = direction;
  for (std::size_t iter = 0; iter <= ws.clusters.size(); ++iter) {
    const ConstraintRow* worst = nullptr;
    double worst_value = -1e-12;
    for (const auto& r : ws.clusters) {
      if (std::find(active.begin(), active.end(), &r) != active.end()) continue;
      const double v = r.dot(d) / r.norm();
      if (v < worst_value) {
        worst_value = v;
        worst = &r;
      }
    }
    if (!worst) break;
    active.push_back(worst);
    d = project_out(direction, active);
  }
  return d;
}

bool ContactExtender::section_search(Config& q, const Config& direction, double accept,
                                     ExtendStats& stats) const {
  ++stats.section_searches;
  const Eigen::Matrix<double, 6, 6> basis = cross_section_basis(direction);
  double f = validity_.clearance(q);
  int queries = 1;
  // Chart units: a unit of translation or of angle moves a sample by at most about 1 (the
  // problem is normalized to the unit sphere), so one step size serves all axes.
  double h = 0.5 * config_.eta;
  constexpr double kSmallest = 1e-5;
  while (h > kSmallest && queries < config_.section_search && !(f > accept)) {
    bool improved = false;
    for (int k = 1; k < 6 && queries < config_.section_search; ++k)
      for (double sign : {1.0, -1.0}) {
        const Config u = canonical(q + sign * h * basis.col(k));
        const double fu = validity_.clearance(u);
        ++queries;
        if (fu > f) {
          f = fu;
          q = u;
          improved = true;
          break;  // next axis from the new point
        }
      }
    if (!improved) h *= 0.5;
  }
  stats.oracle_queries += queries;
  if (!(f > accept)) return false;
  ++stats.section_rescues;
  return true;
}

bool ContactExtender::retract(Config& q, ExtendWorkspace& ws, ExtendStats& stats,
                              const Config* direction) const {
  const StateValidity& sv = validity_;
  const double delta = sv.delta();
  const float accept = static_cast<float>(-config_.node_margin * delta);
  // Forward samples below delta: their minimum decides the forward test (every other sample
  // reads >= delta > accept), the penetrating ones drive Gauss-Newton, all are the contacts.
  auto clears = [&](float threshold) {  // on the contacts of the last accepted() call
    for (const auto& c : ws.contacts)
      if (!(c.distance > threshold)) return false;
    return sv.above_reverse(q, threshold);
  };
  auto accepted = [&] {
    sv.oracle_samples_below(q, delta, ws.contacts, config_.reverse_contacts);
    return clears(accept);
  };
  if (accepted()) return true;
  ++stats.retractions;
  const Config stepped = q;
  using R = ExtendConfig::Retraction;
  // Up to `iterations` steps of one method from q; true once q is accepted.
  auto descend = [&](R method, int iterations) {
    AdamState adam;
    for (int it = 0; it < iterations; ++it) {
      Config dq;
      switch (method) {
        case R::kGaussNewton:
        case R::kGaussNewtonAdam:
          dq = gauss_newton_step(ws.contacts, config_.retract_target * delta);
          break;
        case R::kProjection:
          dq = projection_step(ws.contacts, accept);
          break;
        case R::kAdam:
          dq = adam_step(ws.contacts, delta, adam);
          break;
      }
      if (!dq.allFinite() || dq.isZero(0.0)) break;  // nothing to pull on (only reverse fails)
      q = canonical(q + dq);
      if (accepted()) return true;
    }
    return false;
  };
  const R method = config_.retraction;
  if (descend(method, method == R::kAdam ? kAdamSteps : config_.retract_iterations)) return true;
  if (method == R::kGaussNewtonAdam) {
    // Adam from the stepped pose pulls every contact toward the surface instead of the
    // least-squares compromise (08862's elbows, docs/experiments.md, "Adam as the rescue of
    // Gauss-Newton"). Only a rescue: when it fails too, everything below starts from Gauss-Newton's
    // last iterate, as without it.
    const Config gauss_newton_last = q;
    q = stepped;
    accepted();
    if (descend(R::kAdam, kAdamSteps)) {
      ++stats.adam_rescues;
      return true;
    }
    q = gauss_newton_last;
    accepted();
  }
  if (direction && config_.section_search > 0) {
    // From the better of the stepped pose and the retraction's last iterate.
    Config start = q;
    if (validity_.clearance(stepped) > validity_.clearance(q)) start = stepped;
    if (section_search(start, *direction, accept, stats)) {
      q = start;
      if (accepted()) return true;
    }
  }
  if (config_.deep_margin > 0 && clears(static_cast<float>(-config_.deep_margin * delta))) {
    ++stats.deep_nodes;
    return true;
  }
  ++stats.retraction_failures;
  return false;
}

// The step from q along d / norm, then up to step_halvings retries at half the length from the
// same q; len ends as the length of the accepted attempt.
bool ContactExtender::take_step(const Config& q, const Config& d, double norm, double& len,
                                Config& next, ExtendWorkspace& ws, ExtendStats& stats) const {
  bool ok = false;
  const Config unit = d / norm;
  for (int attempt = 0;; ++attempt, len *= 0.5) {
    next = canonical(q + len * d / norm);
    if (!config_.contact_aware || retract(next, ws, stats, &unit)) {
      ++stats.steps;
      // Lazy: a contact step's node passed its retraction; a straight one is checked here.
      // A step that moves more than a radian in the chart is certified at once, as without
      // lazy edges: on 09301 (seed 3, 15.4k steps) 11 of the 12 steps that moved 1.8-4.4 failed
      // (they cross the chart's pitch boundary, where roll and yaw jump by pi, or turn about
      // the gimbal axis), none of the 2.7k from 2 eta to 1.01 did, and 3 of the 12.7k shorter
      // ones did. Which edges are certified early changes the speed only, never what a path
      // may use.
      const bool eager =
          config_.lazy_edges && config_distance(q, next) > std::max(1.0, 2 * config_.eta);
      if (eager) ++stats.eager_edges;
      ok = config_.lazy_edges && !eager ? (config_.contact_aware || validity_.valid(next))
                                        : validity_.edge_valid(q, next, &stats.edges);
      if (!ok) ++stats.edge_failures;
    }
    if (ok || attempt == config_.step_halvings) break;
  }
  return ok;
}

void ContactExtender::extend(const Config& from, const Config& target, std::vector<Config>& chain,
                             ExtendWorkspace& ws, ExtendStats& stats) const {
  ++stats.extensions;
  Config q = from;
  const std::size_t first = chain.size();
  // Contacts at q; after each accepted step retract() leaves those of the new q.
  if (config_.contact_aware)
    validity_.oracle_samples_below(q, validity_.delta(), ws.contacts, config_.reverse_contacts);
  double previous_len = 0.0;
  for (int step = 0; step < config_.max_steps; ++step) {
    Config dir = chart_difference(q, target);
    const double dist = dir.norm();
    if (dist < 1e-9) break;
    dir /= dist;
    double len = std::min(config_.eta, dist);
    Config d = dir;
    double norm = 1.0;  // d is divided at the step (same rounding as a unit direction times len)
    if (config_.contact_aware) {
      if (!ws.contacts.empty()) ++stats.contact_steps;
      d = project(dir, ws, config_.tangent_cone);
      norm = d.norm();
      if (norm < config_.min_progress) break;  // blocked by the contacts
    }
    Config next;
    bool ok = take_step(q, d, norm, len, next, ws, stats);
    if (!ok && config_.contact_aware && config_.tangent_cone && config_.equality_rescue) {
      // The contacts at q again (the failed retraction left those of its last iterate).
      validity_.oracle_samples_below(q, validity_.delta(), ws.contacts, config_.reverse_contacts);
      const Config e = project(dir, ws, false);
      const double e_norm = e.norm();
      len = std::min(config_.eta, dist);
      if (e_norm >= config_.min_progress && (e / e_norm - d / norm).norm() > 1e-6 &&
          take_step(q, e, e_norm, len, next, ws, stats)) {
        ok = true;
        ++stats.equality_rescues;
      }
    }
    if (!ok) break;
    chain.push_back(next);
    q = next;
    const std::size_t n = chain.size() - first;
    // No progress: the retraction undid the step (net travel over two steps under a quarter of
    // their commanded length).
    if (n >= 3 &&
        config_distance(chain.back(), chain[chain.size() - 3]) < 0.25 * (len + previous_len))
      break;
    previous_len = len;
    if (len >= dist) break;  // reached the target
  }
}

}  // namespace cmg
