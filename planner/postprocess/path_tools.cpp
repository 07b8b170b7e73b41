#include "planner/postprocess/path_tools.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "models/stop_flag.h"

namespace cmg {

int shortcut(std::vector<Config>& path, const StateValidity& validity, int attempts,
             std::uint64_t seed, const std::atomic<bool>* stop) {
  std::mt19937_64 rng(seed);
  int applied = 0;
  for (int a = 0; a < attempts && path.size() > 2; ++a) {
    if ((a & 63) == 0 && stop_requested(stop)) break;  // each applied shortcut is certified
    const std::size_t n = path.size();
    std::size_t i = static_cast<std::size_t>(uniform01(rng) * n);
    std::size_t j = static_cast<std::size_t>(uniform01(rng) * n);
    if (i > j) std::swap(i, j);
    if (j >= n) j = n - 1;
    if (j <= i + 1) continue;
    if (!validity.edge_valid(path[i], path[j])) continue;
    path.erase(path.begin() + static_cast<std::ptrdiff_t>(i + 1),
               path.begin() + static_cast<std::ptrdiff_t>(j));
    ++applied;
  }
  return applied;
}

std::vector<Config> densify_chart(const std::vector<Config>& path, const StateValidity& validity,
                                  double max_displacement) {
  std::vector<Config> out;
  if (path.empty()) return out;
  out.push_back(path.front());
  for (std::size_t i = 1; i < path.size(); ++i) {
    const double disp = validity.displacement(path[i - 1], path[i]);
    const int steps = interpolation_steps(disp, max_displacement);
    for (int s = 1; s < steps; ++s)
      out.push_back(interpolate(path[i - 1], path[i], static_cast<double>(s) / steps));
    out.push_back(path[i]);
  }
  return out;
}

double chart_length(const std::vector<Config>& path) {
  double len = 0;
  for (std::size_t i = 1; i < path.size(); ++i) len += config_distance(path[i - 1], path[i]);
  return len;
}

Revalidation revalidate(const std::vector<Pose>& poses, const ClearanceOracle& oracle,
                        double resolution) {
  Revalidation r;
  r.resolution = resolution;
  r.min_clearance = std::numeric_limits<double>::infinity();
  double radius = 0;
  for (const auto& p : oracle.moving_samples().points()) radius = std::max(radius, double(p.norm()));
  double static_radius = 0;
  if (oracle.has_reverse())
    for (const auto& p : oracle.reverse_samples().points())
      static_radius = std::max(static_radius, double(p.norm()));
  auto check = [&](const Pose& p, std::size_t index) {
    const double f = oracle.combined_clearance(p.isometry());
    ++r.checks;
    if (f < r.min_clearance) {
      r.min_clearance = f;
      r.worst_pose = index;
    }
  };
  if (poses.empty()) return r;
  check(poses.front(), 0);
  for (std::size_t i = 1; i < poses.size(); ++i) {
    const Pose& a = poses[i - 1];
    const Pose& b = poses[i];
    // Rotation moves a point at distance rho by at most angle * rho.
    const double rho = std::max(radius, static_radius + std::max(a.position.norm(), b.position.norm()));
    const double disp = (b.position - a.position).norm() +
                        rho * a.orientation.angularDistance(b.orientation);
    const int steps = interpolation_steps(disp, resolution);
    for (int s = 1; s <= steps; ++s) {
      check(s == steps ? b : interpolate(a, b, static_cast<double>(s) / steps), i - 1);
    }
  }
  r.valid = r.min_clearance > -oracle.config().delta;
  return r;
}

}  // namespace cmg
