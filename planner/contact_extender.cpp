#include "planner/contact_extender.h"

#include <Eigen/Cholesky>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <limits>

namespace cmg {

void ExtendStats::add(const ExtendStats& o) {
  extensions += o.extensions;
  steps += o.steps;
  contact_steps += o.contact_steps;
  retractions += o.retractions;
  retraction_failures += o.retraction_failures;
  deep_nodes += o.deep_nodes;
  edge_failures += o.edge_failures;
  edges.edges += o.edges.edges;
  edges.checks += o.edges.checks;
  oracle_queries += o.oracle_queries;
  oracle_spheres += o.oracle_spheres;
  oracle_points += o.oracle_points;
}

namespace {

// Greedy clustering of contact rows by direction, deepest contact first: a cheap, deterministic
// stand-in for TR-RRT's K-means that also keeps the most penetrating constraint of each cluster.
void cluster_rows(std::vector<Contact>& contacts, const ExtendConfig& c,
                  std::vector<ConstraintRow>& clusters) {
  clusters.clear();
  std::sort(contacts.begin(), contacts.end(),
            [](const Contact& a, const Contact& b) { return a.distance < b.distance; });
  for (const auto& contact : contacts) {
    const double n = contact.row.norm();
    if (n < 1e-9) continue;
    const ConstraintRow r = contact.row / n;
    bool merged = false;
    for (const auto& k : clusters)
      if (k.dot(r) / k.norm() > c.cluster_cosine) {
        merged = true;
        break;
      }
    if (merged) continue;
    clusters.push_back(contact.row);
    if (static_cast<int>(clusters.size()) >= c.max_clusters) break;
  }
}

// Projection of v onto the null space of the given rows (least squares).
Config project_out(const Config& v, const std::vector<const ConstraintRow*>& rows) {
  if (rows.empty()) return v;
  Eigen::Matrix<double, Eigen::Dynamic, 6> n(rows.size(), 6);
  for (std::size_t i = 0; i < rows.size(); ++i) n.row(i) = rows[i]->transpose();
  const Eigen::MatrixXd gram = n * n.transpose();
  const Eigen::VectorXd lambda = gram.completeOrthogonalDecomposition().solve(n * v);
  return v - n.transpose() * lambda;
}

}  // namespace

Config ContactExtender::project(const Config& direction, ExtendWorkspace& ws) const {
  if (ws.contacts.empty()) return direction;
  cluster_rows(ws.contacts, config_, ws.clusters);
  if (!config_.tangent_cone) {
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

bool ContactExtender::retract(Config& q, ExtendWorkspace& ws, ExtendStats& stats) const {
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
    sv.oracle_samples_below(q, delta, ws.contacts);
    return clears(accept);
  };
  if (accepted()) return true;
  ++stats.retractions;
  for (int it = 0; it < config_.retract_iterations; ++it) {
    // Gauss-Newton on the penetrating samples: J dq = target - d, minimum norm, damped.
    Eigen::Matrix<double, 6, 6> jtj = Eigen::Matrix<double, 6, 6>::Identity() * 1e-6;
    Config jtr = Config::Zero();
    const double target = 0.25 * delta;  // aim a little outside so the margin test passes
    int penetrating = 0;
    for (const auto& c : ws.contacts) {
      if (!(c.distance < 0.0f)) continue;
      ++penetrating;
      jtj += c.row * c.row.transpose();
      jtr += c.row * (target - c.distance);
    }
    if (penetrating == 0) break;  // only the reverse direction fails: nothing to pull on
    const Config dq = jtj.ldlt().solve(jtr);
    if (!dq.allFinite()) break;
    q = canonical(q + dq);
    if (accepted()) return true;
  }
  if (config_.deep_margin > 0 && clears(static_cast<float>(-config_.deep_margin * delta))) {
    ++stats.deep_nodes;
    return true;
  }
  ++stats.retraction_failures;
  return false;
}

void ContactExtender::extend(const Config& from, const Config& target, std::vector<Config>& chain,
                             ExtendWorkspace& ws, ExtendStats& stats) const {
  ++stats.extensions;
  Config q = from;
  const std::size_t first = chain.size();
  // Contacts at q; after each accepted step retract() leaves those of the new q.
  if (config_.contact_aware) validity_.oracle_samples_below(q, validity_.delta(), ws.contacts);
  for (int step = 0; step < config_.max_steps; ++step) {
    Config dir = chart_difference(q, target);
    const double dist = dir.norm();
    if (dist < 1e-9) break;
    dir /= dist;
    const double len = std::min(config_.eta, dist);
    Config next;
    if (config_.contact_aware) {
      const bool in_contact = !ws.contacts.empty();
      Config d = project(dir, ws);
      if (in_contact) ++stats.contact_steps;
      const double norm = d.norm();
      if (norm < config_.min_progress) break;  // blocked by the contacts
      next = canonical(q + len * d / norm);
      if (!retract(next, ws, stats)) break;
    } else {
      next = canonical(q + len * dir);
    }
    ++stats.steps;
    if (!validity_.edge_valid(q, next, &stats.edges)) {
      ++stats.edge_failures;
      break;
    }
    chain.push_back(next);
    q = next;
    const std::size_t n = chain.size() - first;
    // No progress: the retraction undid the step.
    if (n >= 3 && config_distance(chain.back(), chain[chain.size() - 3]) < 0.5 * config_.eta) break;
    if (len >= dist) break;  // reached the target
  }
}

}  // namespace cmg
