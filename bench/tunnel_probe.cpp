// Is there a delta-free passage along an arc? For each angle phi of a circular arc (a sleeve
// following a bent rod, a ring around a hook), the best clearance over the cross-section at phi:
//   F*(phi) = max over (radial offset, offset along the normal, three small rotations) of F(q),
// with F the planner's own oracle (both directions, feature samples, exact w.r.t. the grid).
// The moving frame rides the arc: its position is centre + Rot(n, phi)(start - centre) and its
// orientation Rot(n, phi) * R_start, each perturbed by the optimised offsets. A passage exists
// along this family only if min_phi F* > -delta; a local optimiser (pattern search, warm start
// from the previous phi plus random restarts) gives a lower bound on F*, so a negative verdict is
// strong evidence, not a proof. Used to analyse the tunnel of instance 08862.
//
// Usage: bench_tunnel_probe INSTANCE --centre X Y Z [--normal X Y Z] [--from X Y Z] --sweep DEG
//   positions in the normalized frame of `cmg inspect`; phi = 0 at --from (default: the start)
//   with the start's orientation turned by --turn0 about the normal
//   --exact N: each section's optimum re-measured by exact point depth
//     (planner/geometry/exact_depth.h),
//   --write-path FILE: the optima as a path for `cmg replay`, --resolution: the grid's nodes
#include <CLI/CLI.hpp>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "models/atomic_file.h"
#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/exact_depth.h"
#include "planner/geometry/problem_setup.h"
#include "planner/search/contact_extender.h"

namespace {

using namespace cmg;

struct ProbeArgs {
  std::string instance;
  std::vector<double> centre{0, 0, 0}, normal{0, 1, 0}, from;
  double sweep_deg = 90, step_deg = 1;
  double turn0_deg = 0;  ///< orientation at phi = 0: Rot(normal, turn0) * R_start
  int restarts = 6;
  bool paper_samples = false;  ///< 10,000 area samples of the moving part only (the paper's set)
  int resolution = SdfGridConfig{}.resolution;  ///< grid nodes along the longest axis
  // --extend-test: can the planner's extender follow the tunnel with perfect guidance?
  bool extend_test = false;
  bool chain = false;        ///< extend test: each extension starts where the previous one ended
  std::string write_path;    ///< the sections' best poses as a path file, for `cmg replay`
  int exact_samples = 0;     ///< > 0: exact point depth at every section's best pose
  double spin_scan_deg = 0;  ///< > 0: F of each section's best pose spun about the tangent
  double node_margin = 0.98;
  std::string retraction = "gauss-newton";
  int step_halvings = 0;
  int section_search = 0;
  bool reverse_contacts = false;
  double eta = 0.01;
};

// Offsets: radial, along the normal, rotation about the normal, the radial and the tangent.
using Offsets = std::array<double, 5>;

// From each section's best pose, one extension toward the next section's: the fraction of the
// gap it closes (1 = reached). Separates "the extender cannot follow the tunnel" from "the
// search never proposes the right target". With --chain each extension starts where the previous
// one ended (a tree fed exactly the section optima as samples): how far along the arc it gets.
void run_extend_test(const ProbeArgs& a, const ClearanceOracle& oracle,
                     const std::vector<Config>& sections) {
  const StateValidity sv(oracle);
  ExtendConfig ec;
  ec.node_margin = a.node_margin;
  ec.retraction = parse_retraction(a.retraction);
  ec.step_halvings = a.step_halvings;
  ec.section_search = a.section_search;
  ec.reverse_contacts = a.reverse_contacts;
  ec.eta = a.eta;
  ec.max_steps = 200;
  const ContactExtender extender(sv, ec);
  std::printf(
      "# extend test%s: node margin %.3f, %s, %d halvings, eta %.4f, section search %d, "
      "reverse contacts %d\n",
      a.chain ? " (chained)" : "", a.node_margin, a.retraction.c_str(), a.step_halvings, a.eta,
      a.section_search, int(a.reverse_contacts));
  std::printf("# section closed_fraction nodes F_end retraction_failures\n");
  int reached = 0;
  Config from = sections.front();
  for (std::size_t i = 0; i + 1 < sections.size(); ++i) {
    if (!a.chain) from = sections[i];
    std::vector<Config> chain;
    ExtendWorkspace ws;
    ExtendStats st;
    extender.extend(from, sections[i + 1], chain, ws, st);
    const double gap = config_distance(from, sections[i + 1]);
    const Config end = chain.empty() ? from : chain.back();
    from = end;
    const double closed = 1.0 - config_distance(end, sections[i + 1]) / gap;
    reached += closed > 0.99;
    std::printf("%4zu %+.3f %4zu %+.5f %llu\n", i, closed, chain.size(), sv.clearance(end),
                static_cast<unsigned long long>(st.retraction_failures));
  }
  std::printf("# %d of %zu section gaps closed\n", reached, sections.size() - 1);
}

}  // namespace

int main(int argc, char** argv) {
  ProbeArgs a;
  CLI::App app{"Best clearance over the cross-sections of an arc (delta-free passage probe)"};
  app.add_option("instance", a.instance, "instance.json or scene file")->required();
  app.add_option("--centre", a.centre, "arc centre (normalized frame)")->expected(3)->required();
  app.add_option("--normal", a.normal, "arc axis; phi turns about it (right hand)")
      ->expected(3)
      ->capture_default_str();
  app.add_option("--from", a.from,
                 "position at phi = 0, with the start's orientation (default: the start pose)")
      ->expected(3);
  app.add_option("--turn0", a.turn0_deg,
                 "orientation at phi = 0: the start's turned by this about the normal (deg)")
      ->capture_default_str();
  app.add_option("--sweep", a.sweep_deg, "arc angle in degrees (sign = direction)")
      ->capture_default_str();
  app.add_option("--step", a.step_deg, "angle between cross-sections, degrees")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--restarts", a.restarts, "random restarts per cross-section")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  app.add_flag("--paper-samples", a.paper_samples,
               "the paper's sample set: 10,000 area samples, moving part in the static grid only");
  app.add_option("--resolution", a.resolution, "SDF grid nodes along the longest axis")
      ->check(CLI::Range(16, 1024))
      ->capture_default_str();
  app.add_flag("--extend-test", a.extend_test,
               "after the sweep, extend (the planner's ContactExtender) from each section's best "
               "pose toward the next one and report how far it gets");
  app.add_flag("--chain", a.chain,
               "extend test: start each extension where the previous one ended, as a tree fed the "
               "section optima as samples would");
  app.add_option("--write-path", a.write_path,
                 "write the sections' best poses as a path file (input units, with a sidecar) so "
                 "that `cmg replay` checks them with MuJoCo and FCL on the real meshes");
  app.add_option(
         "--exact", a.exact_samples,
         "also the exact depth at each section's best pose: this many area samples per part "
         "plus every vertex, brute-force distance and winding-number sign")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--spin-scan", a.spin_scan_deg,
                 "also F of each section's best pose turned about the arc's tangent (the spin of a "
                 "sleeve on a rod) in steps of this many degrees; prints the share of spins that "
                 "are delta-free and the delta-free window around the best pose's spin")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--node-margin", a.node_margin, "extend test: node margin")->capture_default_str();
  app.add_option("--retraction", a.retraction,
                 "extend test: gauss-newton | projection | adam | gauss-newton-adam (the probe "
                 "keeps the settings of the 08862 elbow experiments, not the "
                 "planner's defaults)")
      ->capture_default_str();
  app.add_option("--step-halvings", a.step_halvings, "extend test: step halvings")
      ->capture_default_str();
  app.add_option("--section-search", a.section_search, "extend test: section search budget")
      ->capture_default_str();
  app.add_option("--eta", a.eta, "extend test: step length")->capture_default_str();
  app.add_flag("--reverse-contacts", a.reverse_contacts, "extend test: reverse contacts too");
  CLI11_PARSE(app, argc, argv);

  SetupConfig sc;
  sc.cache_dir = default_cache_dir();
  sc.sdf.resolution = a.resolution;
  if (a.paper_samples) {
    sc.feature_samples = false;
    sc.oracle.reverse = false;
  }
  PreparedProblem pp;
  try {
    pp = prepare_problem(load_problem(a.instance), sc);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
  const ClearanceOracle& oracle = *pp.oracle;
  const Eigen::Vector3d c(a.centre[0], a.centre[1], a.centre[2]);
  Eigen::Vector3d n(a.normal[0], a.normal[1], a.normal[2]);
  if (!(n.norm() > 0)) {
    std::fprintf(stderr, "error: --normal must be non-zero\n");
    return 2;
  }
  n.normalize();
  const Eigen::Isometry3d start = pp.normalized.start.isometry();
  const Eigen::Vector3d p0 =
      a.from.empty() ? start.translation() : Eigen::Vector3d(a.from[0], a.from[1], a.from[2]);
  const Eigen::Vector3d r0 = p0 - c;
  if (!(r0.cross(n).norm() > 1e-9)) {
    std::fprintf(stderr, "error: the arc's start lies on its axis (radius 0)\n");
    return 2;
  }
  const Eigen::Matrix3d orientation0 =
      Eigen::AngleAxisd(a.turn0_deg * M_PI / 180.0, n).toRotationMatrix() * start.linear();
  auto pose = [&](double phi, const Offsets& v) {
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(phi, n).toRotationMatrix();
    const Eigen::Vector3d radial = (turn * r0).normalized();
    const Eigen::Vector3d tangent = n.cross(radial);
    Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
    t.translation() = c + turn * r0 + v[0] * radial + v[1] * n;
    t.linear() = (Eigen::AngleAxisd(v[2], n) * Eigen::AngleAxisd(v[3], radial) *
                  Eigen::AngleAxisd(v[4], tangent))
                     .toRotationMatrix() *
                 turn * orientation0;
    return t;
  };
  std::printf("# %s, delta %.4f, grid %d (spacing %.5f), %s; start F %.5f\n", a.instance.c_str(),
              oracle.config().delta, a.resolution, pp.static_sdf->spacing(),
              a.paper_samples ? "paper samples (area only, forward only)"
                              : "default samples (area + features, both directions)",
              oracle.combined_clearance(start));
  std::printf("# phi_deg F* radial normal rot_n rot_radial rot_tangent\n");
  std::vector<Config> section_best;
  std::vector<Offsets> section_offsets;
  std::mt19937_64 rng(1);
  std::normal_distribution<double> gauss(0.0, 1.0);
  Offsets v{};
  double worst = INFINITY, worst_phi = 0;
  const int steps = static_cast<int>(std::floor(std::abs(a.sweep_deg) / a.step_deg + 1e-9));
  for (int s = 0; s <= steps; ++s) {
    const double phi = std::copysign(s * a.step_deg, a.sweep_deg) * M_PI / 180.0;
    double best = -INFINITY;
    Offsets best_v = v;
    for (int r = 0; r <= a.restarts; ++r) {
      Offsets w = v;
      if (r > 0) {
        const Offsets sigma{0.003, 0.002, 0.2, 0.03, 0.03};
        for (int k = 0; k < 5; ++k) w[k] += sigma[k] * gauss(rng);
      }
      double f = oracle.combined_clearance(pose(phi, w));
      Offsets h{0.004, 0.004, 0.1, 0.04, 0.04};
      while (h[0] > 2e-6) {
        bool improved = false;
        for (int k = 0; k < 5; ++k)
          for (double sign : {1.0, -1.0}) {
            Offsets u = w;
            u[k] += sign * h[k];
            const double fu = oracle.combined_clearance(pose(phi, u));
            if (fu > f) {
              f = fu;
              w = u;
              improved = true;
            }
          }
        if (!improved)
          for (double& x : h) x *= 0.5;
      }
      if (f > best) {
        best = f;
        best_v = w;
      }
    }
    v = best_v;
    section_best.push_back(isometry_to_config(pose(phi, v)));
    section_offsets.push_back(v);
    if (best < worst) {
      worst = best;
      worst_phi = phi * 180.0 / M_PI;
    }
    std::printf("%7.2f %+.5f %+.4f %+.4f %+.3f %+.3f %+.3f\n", phi * 180.0 / M_PI, best, v[0], v[1],
                v[2], v[3], v[4]);
  }
  std::printf("# worst F* %.5f at phi %.2f deg: %s\n", worst, worst_phi,
              worst > -oracle.config().delta ? "passage found (F* > -delta everywhere)"
                                             : "no delta-free passage found along this arc");
  if (a.spin_scan_deg > 0) {
    // Spin about the tangent: free for a round bore on a round rod, quantized when both are
    // faceted prisms (the facets must line up once the fit is tight).
    const int n_spins = std::max(1, static_cast<int>(std::floor(360.0 / a.spin_scan_deg + 1e-9)));
    std::printf("# spin scan, %d spins of %.2f deg\n# phi_deg delta-free_share window_deg(-, +)\n",
                n_spins, a.spin_scan_deg);
    const double delta = oracle.config().delta;
    for (std::size_t s = 0; s < section_offsets.size(); ++s) {
      const double phi = std::copysign(s * a.step_deg, a.sweep_deg) * M_PI / 180.0;
      std::vector<bool> free(n_spins);
      int count = 0;
      for (int k = 0; k < n_spins; ++k) {
        Offsets w = section_offsets[s];
        w[4] += k * a.spin_scan_deg * M_PI / 180.0;
        free[k] = oracle.combined_clearance(pose(phi, w)) > -delta;
        count += free[k];
      }
      int minus = 0, plus = 0;  // contiguous delta-free spins on either side of the best pose's
      while (free[0] && plus + 1 < n_spins && free[plus + 1]) ++plus;
      while (free[0] && minus + 1 < n_spins - plus && free[n_spins - 1 - minus]) ++minus;
      if (count == n_spins)
        std::printf("%7.2f 1.000 all\n", phi * 180.0 / M_PI);
      else
        std::printf("%7.2f %.3f %.1f %.1f\n", phi * 180.0 / M_PI, double(count) / n_spins,
                    -minus * a.spin_scan_deg, plus * a.spin_scan_deg);
    }
  }
  if (a.exact_samples > 0) {
    const DensePoints dense = dense_points(pp, a.exact_samples);
    std::printf(
        "# exact depth, %d area samples per part + vertices\n"
        "# section F_grid F_exact deepest_point (part, area|vertex, index, position at q)\n",
        a.exact_samples);
    double worst_exact = INFINITY;
    for (std::size_t i = 0; i < section_best.size(); ++i) {
      const ExactDepth e = exact_depth(pp, dense, section_best[i]);
      worst_exact = std::min(worst_exact, e.depth);
      const bool vertex = e.vertex(dense);
      std::printf("%4zu %+.5f %+.5f %s %s %zu (%+.4f %+.4f %+.4f)\n", i,
                  oracle.combined_clearance(config_to_isometry(section_best[i])), e.depth,
                  e.moving_point ? "moving" : "static", vertex ? "vertex" : "area",
                  vertex ? e.index - dense.area_samples : e.index, e.world.x(), e.world.y(),
                  e.world.z());
    }
    std::printf("# worst exact %.5f\n", worst_exact);
  }
  if (!a.write_path.empty()) {
    Path path;
    for (const Config& q : section_best)
      path.poses.push_back(pp.normalized.normalization.to_world(config_to_pose(q)));
    write_path(path, a.write_path, pp.problem.path_frame);
    nlohmann::json sidecar = {{"format", "cmg-path-1"},
                              {"planner", "tunnel-probe"},
                              {"problem_file", std::filesystem::absolute(a.instance).string()},
                              {"setup", to_json(sc)}};
    sidecar.update(pp.problem.path_frame.to_json());
    write_file_atomic(sidecar_file(a.write_path), sidecar.dump(2) + "\n");
  }
  if (a.extend_test) run_extend_test(a, oracle, section_best);
  return 0;
}
