#include "planner/clearance_oracle.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numeric>

#include "models/error.h"
#include "planner/grid_lookup.h"

namespace cmg {
namespace {

// Spreads the low 10 bits of v so that two zero bits separate each (for 30-bit Morton codes).
std::uint32_t spread_bits(std::uint32_t v) {
  v &= 0x3ff;
  v = (v | (v << 16)) & 0x030000ff;
  v = (v | (v << 8)) & 0x0300f00f;
  v = (v | (v << 4)) & 0x030c30c3;
  v = (v | (v << 2)) & 0x09249249;
  return v;
}

SampleHierarchy::Sphere bounding_sphere(const Eigen::Vector3f* begin, const Eigen::Vector3f* end) {
  Eigen::AlignedBox3f box;
  for (auto* p = begin; p != end; ++p) box.extend(*p);
  SampleHierarchy::Sphere s{box.center(), 0.0f, 0, 0};
  for (auto* p = begin; p != end; ++p) s.radius = std::max(s.radius, (*p - s.center).norm());
  s.radius *= 1.0f + 1e-6f;  // float rounding must not make the sphere exclude a point
  return s;
}

// Pose as float matrix + translation for the hot loops.
struct FloatPose {
  Eigen::Matrix3f r;
  Eigen::Vector3f t;
  explicit FloatPose(const Eigen::Isometry3d& p)
      : r(p.rotation().cast<float>()), t(p.translation().cast<float>()) {}
  Eigen::Vector3f operator()(const Eigen::Vector3f& x) const { return r * x + t; }
};

// The interpolant is L-Lipschitz; float rounding of the lookups adds a little slack.
float skip_constant(const SdfGrid& grid) { return static_cast<float>(grid.lipschitz()) * 1.0001f; }

// True iff every sample's value exceeds `threshold`, descending the sphere hierarchy.
bool all_above(const SampleHierarchy& s, const GridLookup& grid, float lipschitz, const FloatPose& pose,
               float threshold) {
  if (s.size() == 0) return true;
  const auto& root = s.root();
  if (grid.value(pose(root.center)) - lipschitz * root.radius > threshold) return true;
  const auto& clusters = s.clusters();
  const auto& points = s.points();
  for (const auto& group : s.groups()) {
    if (grid.value(pose(group.center)) - lipschitz * group.radius > threshold) continue;
    for (int c = group.begin; c < group.end; ++c) {
      const auto& cl = clusters[c];
      if (grid.value(pose(cl.center)) - lipschitz * cl.radius > threshold) continue;
      for (int p = cl.begin; p < cl.end; ++p)
        if (!(grid.value(pose(points[p])) > threshold)) return false;
    }
  }
  return true;
}

// Exact minimum of the sample values, skipping clusters whose lower bound cannot beat it.
float minimum(const SampleHierarchy& s, const GridLookup& grid, float lipschitz, const FloatPose& pose) {
  if (s.size() == 0) return std::numeric_limits<float>::infinity();
  const auto& groups = s.groups();
  const auto& clusters = s.clusters();
  const auto& points = s.points();
  // Group lower bounds; a fixed stack buffer covers up to 256 groups (131k samples).
  constexpr int kStack = 256;
  float stack_lb[kStack];
  thread_local std::vector<float> heap_lb;
  float* lb = stack_lb;
  if (groups.size() > kStack) {
    if (heap_lb.size() < groups.size()) heap_lb.resize(groups.size());
    lb = heap_lb.data();
  }
  std::size_t first = 0;
  for (std::size_t g = 0; g < groups.size(); ++g) {
    lb[g] = grid.value(pose(groups[g].center)) - lipschitz * groups[g].radius;
    if (lb[g] < lb[first]) first = g;
  }
  float best = std::numeric_limits<float>::infinity();
  auto scan_group = [&](std::size_t g) {
    for (int c = groups[g].begin; c < groups[g].end; ++c) {
      const auto& cl = clusters[c];
      if (grid.value(pose(cl.center)) - lipschitz * cl.radius >= best) continue;
      for (int p = cl.begin; p < cl.end; ++p) best = std::min(best, grid.value(pose(points[p])));
    }
  };
  scan_group(first);  // the most promising group first gives a tight bound early
  for (std::size_t g = 0; g < groups.size(); ++g)
    if (g != first && lb[g] < best) scan_group(g);
  return best;
}

}  // namespace

SampleHierarchy::SampleHierarchy(const std::vector<Eigen::Vector3f>& input) {
  if (input.empty()) return;
  Eigen::AlignedBox3f box;
  for (const auto& p : input) box.extend(p);
  const Eigen::Vector3f extent = box.sizes().cwiseMax(1e-12f);
  std::vector<std::pair<std::uint32_t, int>> keyed(input.size());
  for (std::size_t n = 0; n < input.size(); ++n) {
    const Eigen::Vector3f u = ((input[n] - box.min()).cwiseQuotient(extent) * 1023.0f);
    const auto q = [](float x) { return static_cast<std::uint32_t>(std::clamp(x, 0.0f, 1023.0f)); };
    keyed[n] = {spread_bits(q(u.x())) | (spread_bits(q(u.y())) << 1) | (spread_bits(q(u.z())) << 2),
                static_cast<int>(n)};
  }
  std::stable_sort(keyed.begin(), keyed.end());
  points_.reserve(input.size());
  for (const auto& [code, n] : keyed) points_.push_back(input[n]);

  const int n = static_cast<int>(points_.size());
  for (int b = 0; b < n; b += kClusterSize) {
    const int e = std::min(n, b + kClusterSize);
    Sphere s = bounding_sphere(points_.data() + b, points_.data() + e);
    s.begin = b;
    s.end = e;
    clusters_.push_back(s);
  }
  const int nc = static_cast<int>(clusters_.size());
  for (int b = 0; b < nc; b += kGroupSize) {
    const int e = std::min(nc, b + kGroupSize);
    const int pb = clusters_[b].begin, pe = clusters_[e - 1].end;
    Sphere s = bounding_sphere(points_.data() + pb, points_.data() + pe);
    s.begin = b;
    s.end = e;
    groups_.push_back(s);
  }
  root_ = bounding_sphere(points_.data(), points_.data() + n);
  root_.begin = 0;
  root_.end = static_cast<int>(groups_.size());
}

ClearanceOracle::ClearanceOracle(std::shared_ptr<const SdfGrid> static_sdf,
                                 const std::vector<Eigen::Vector3f>& moving_samples,
                                 OracleConfig config, std::shared_ptr<const SdfGrid> moving_sdf,
                                 const std::vector<Eigen::Vector3f>& static_samples)
    : static_sdf_(std::move(static_sdf)),
      moving_sdf_(std::move(moving_sdf)),
      moving_(moving_samples),
      reverse_(static_samples),
      config_(config) {
  if (!static_sdf_ || static_sdf_->data().empty())
    throw InputError("clearance oracle needs a built static SDF grid");
  if (moving_samples.empty()) throw InputError("clearance oracle needs moving-part samples");
  if (!(config_.delta >= 0.0) || !std::isfinite(config_.delta))
    throw InputError("delta must be a finite number >= 0, got " + std::to_string(config_.delta));
}

double ClearanceOracle::clearance(const Eigen::Isometry3d& pose) const {
  const GridLookup grid(*static_sdf_);
  return minimum(moving_, grid, skip_constant(*static_sdf_), FloatPose(pose));
}

double ClearanceOracle::reverse_clearance(const Eigen::Isometry3d& pose) const {
  if (!moving_sdf_ || reverse_.size() == 0) return std::numeric_limits<double>::infinity();
  const GridLookup grid(*moving_sdf_);
  return minimum(reverse_, grid, skip_constant(*moving_sdf_), FloatPose(pose.inverse()));
}

double ClearanceOracle::combined_clearance(const Eigen::Isometry3d& pose) const {
  const double forward = clearance(pose);
  return has_reverse() ? std::min(forward, reverse_clearance(pose)) : forward;
}

bool ClearanceOracle::is_above(const Eigen::Isometry3d& pose, double threshold) const {
  const float t = static_cast<float>(threshold);
  if (!all_above(moving_, GridLookup(*static_sdf_), skip_constant(*static_sdf_), FloatPose(pose), t))
    return false;
  if (!has_reverse()) return true;
  return all_above(reverse_, GridLookup(*moving_sdf_), skip_constant(*moving_sdf_),
                   FloatPose(pose.inverse()), t);
}

std::size_t ClearanceOracle::contacts(const Config& q, std::vector<Contact>& out) const {
  out.clear();
  const Eigen::Isometry3d iso = config_to_isometry(q);
  const FloatPose pose(iso);
  const GridLookup grid(*static_sdf_);
  const float lipschitz = skip_constant(*static_sdf_);
  const float delta = static_cast<float>(config_.delta);
  const auto derivs = rpy_rotation_derivatives(q[3], q[4], q[5]);
  const auto& points = moving_.points();
  for (const auto& cl : moving_.clusters()) {
    const float center = grid.value(pose(cl.center));
    const float reach = lipschitz * cl.radius;
    if (center - reach >= delta || center + reach <= -delta) continue;  // no |d| < delta inside
    for (int p = cl.begin; p < cl.end; ++p) {
      const Eigen::Vector3f x = pose(points[p]);
      Eigen::Vector3f g;
      const float d = grid.value_and_gradient(x, g);
      if (!(std::abs(d) < delta)) continue;
      Contact c;
      c.sample = p;
      c.distance = d;
      c.point = x;
      c.normal = g;
      const Eigen::Vector3d n = g.cast<double>();
      const Eigen::Vector3d local = points[p].cast<double>();
      c.row.head<3>() = n;
      for (int a = 0; a < 3; ++a) c.row[3 + a] = n.dot(derivs[a] * local);
      out.push_back(c);
    }
  }
  return out.size();
}

}  // namespace cmg
