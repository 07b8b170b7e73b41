#include "sim/point_depth.h"

#include <omp.h>

#include <limits>

#include "models/surface_sampler.h"

namespace cmg::sim {
namespace {

std::vector<Eigen::Vector3d> surface_points(const Mesh& mesh, int area_samples,
                                            std::uint64_t seed) {
  std::vector<Eigen::Vector3d> out;
  for (const auto& p : sample_surface(mesh, area_samples, seed).points)
    out.push_back(p.cast<double>());
  out.insert(out.end(), mesh.vertices.begin(), mesh.vertices.end());
  return out;
}

struct Deepest {
  double value = std::numeric_limits<double>::infinity();
  std::size_t index = 0;  ///< moving points first, then static ones
  // Lower value, ties to the lower index: the result does not depend on the thread count.
  bool beats(const Deepest& o) const {
    return value < o.value || (value == o.value && index < o.index);
  }
};

}  // namespace

PointDepth::PointDepth(const Mesh& static_mesh, const Mesh& moving_mesh,
                       const PointDepthConfig& config)
    : static_query_(static_mesh),
      moving_query_(moving_mesh),
      static_box_(static_mesh.bounds()),
      moving_box_(moving_mesh.bounds()),
      moving_points_(surface_points(moving_mesh, config.area_samples, config.seed)),
      static_points_(surface_points(static_mesh, config.area_samples, config.seed + 1)) {}

PointDepthResult PointDepth::at(const Eigen::Isometry3d& pose, int threads) const {
  const Eigen::Isometry3d inverse = pose.inverse();
  const std::size_t nm = moving_points_.size();
  const long n = static_cast<long>(nm + static_points_.size());
  // Point k at the pose, in the frame of the part it may be inside.
  auto placed = [&](std::size_t k) -> Eigen::Vector3d {
    return k < nm ? Eigen::Vector3d(pose * moving_points_[k])
                  : Eigen::Vector3d(inverse * static_points_[k - nm]);
  };
  Deepest best;
#pragma omp parallel if (!omp_in_parallel()) \
    num_threads(threads > 0 ? threads : omp_get_max_threads())
  {
    Deepest mine;
#pragma omp for schedule(static, 4096) nowait
    for (long i = 0; i < n; ++i) {
      const std::size_t k = static_cast<std::size_t>(i);
      const Eigen::Vector3d p = placed(k);
      const bool moving = k < nm;
      if (!(moving ? static_box_ : moving_box_).contains(p)) continue;
      const double d = (moving ? static_query_ : moving_query_).signed_distance(p);
      if (const Deepest here{d, k}; here.beats(mine)) mine = here;
    }
#pragma omp critical
    if (mine.beats(best)) best = mine;
  }
  PointDepthResult r;
  r.clearance = best.value;
  if (best.value < std::numeric_limits<double>::infinity()) {
    r.moving_point = best.index < nm;
    r.world = r.moving_point ? placed(best.index) : static_points_[best.index - nm];
  }
  return r;
}

}  // namespace cmg::sim
