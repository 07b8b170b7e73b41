#include "planner/postprocess/path_certifier.h"

#include <fcl/fcl.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "models/stop_flag.h"
#include "planner/postprocess/fcl_bvh.h"

namespace cmg {
namespace {

// Ray parity of point p against a closed mesh (Moller-Trumbore along one fixed, generic
// direction): true iff p lies inside. A ray through an edge or vertex is improbable along this
// direction; a double-sided (unoriented) mesh counts every crossing twice and reads "outside".
bool inside(const Mesh& m, const Eigen::Vector3d& p) {
  const Eigen::Vector3d dir = Eigen::Vector3d(0.2673, 0.5345, 0.8018).normalized();
  int crossings = 0;
  for (const auto& tri : m.triangles) {
    const Eigen::Vector3d a = m.vertices[tri[0]], e1 = m.vertices[tri[1]] - a,
                          e2 = m.vertices[tri[2]] - a;
    const Eigen::Vector3d h = dir.cross(e2);
    const double det = e1.dot(h);
    if (std::abs(det) < 1e-300) continue;
    const Eigen::Vector3d s = p - a;
    const double u = s.dot(h) / det;
    if (u < 0 || u > 1) continue;
    const Eigen::Vector3d q = s.cross(e1);
    const double v = dir.dot(q) / det;
    if (v < 0 || u + v > 1) continue;
    if (e2.dot(q) / det > 0) ++crossings;
  }
  return crossings % 2 == 1;
}

// FCL distances and the bound carry rounding of ~1e-15 relative; a bound must clear this.
constexpr double kBoundSlack = 1e-12;

struct MotionOutcome {
  bool free = true;
  bool discrete = false;
  double hit_t = std::numeric_limits<double>::quiet_NaN();
  double bound = std::numeric_limits<double>::infinity();
  std::uint64_t collisions = 0, distances = 0;
};

}  // namespace

struct PathCertifier::Impl {
  std::shared_ptr<FclMeshModel> static_model, moving_model;
  Mesh static_mesh, moving_mesh;  ///< the moving mesh in the pivot's frame
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  double radius = 0.0;  ///< about the pivot

  // Poses in the pivot's frame: the moving mesh shifted by -pivot, so (R, t) of the moving part's
  // frame is (R, t + R pivot) of the pivot's, and lerp + slerp of those moves the pivot straight.
  Pose to_pivot(const Pose& p) const {
    Pose q = p;
    q.position += p.orientation * pivot;
    return q;
  }
  bool collides(const Eigen::Isometry3d& pose) const {
    fcl::CollisionRequestd request;
    fcl::CollisionResultd result;
    fcl::collide(static_model.get(), fcl::Transform3d::Identity(), moving_model.get(),
                 fcl::Transform3d(pose.matrix()), request, result);
    return result.isCollision();
  }
  double distance(const Eigen::Isometry3d& pose) const {
    fcl::DistanceRequestd request;  // exact
    fcl::DistanceResultd result;
    fcl::distance(static_model.get(), fcl::Transform3d::Identity(), moving_model.get(),
                  fcl::Transform3d(pose.matrix()), request, result);
    return std::max(0.0, result.min_distance);
  }
  double travel(const Pose& a, const Pose& b) const {
    // Chord <= arc: a point at |p| <= r moves by at most r x the rotation angle.
    return (b.position - a.position).norm() + radius * a.orientation.angularDistance(b.orientation);
  }

  MotionOutcome motion(const Pose& a, const Pose& b, double da, double db,
                       double resolution) const {
    MotionOutcome out;
    const double length = travel(a, b);
    struct Piece {
      double s0, s1, d0, d1;
    };
    std::vector<Piece> stack{{0.0, 1.0, da, db}};
    while (!stack.empty()) {
      const Piece p = stack.back();
      stack.pop_back();
      const double travel = (p.s1 - p.s0) * length;
      const double lower = 0.5 * (p.d0 + p.d1 - travel);
      if (lower > kBoundSlack) {
        out.bound = std::min(out.bound, lower);
        continue;
      }
      if (travel <= resolution) {
        out.discrete = true;
        out.bound = std::min(out.bound, std::min(p.d0, p.d1));
        continue;
      }
      const double sm = 0.5 * (p.s0 + p.s1);
      // A sub-motion one ulp of s wide that still travels more than the resolution (a motion of
      // about resolution / 1e-16) cannot be split further: not certified.
      if (!(sm > p.s0 && sm < p.s1)) {
        out.free = false;
        out.hit_t = p.s0;
        return out;
      }
      const Eigen::Isometry3d m = interpolate(a, b, sm).isometry();
      ++out.collisions;
      double dm = 0.0;
      if (!collides(m)) {
        ++out.distances;
        dm = distance(m);
      }
      if (!(dm > 0.0)) {
        out.free = false;
        out.hit_t = sm;
        return out;
      }
      stack.push_back({sm, p.s1, dm, p.d1});
      stack.push_back({p.s0, sm, p.d0, dm});
    }
    return out;
  }
};

PathCertifier::PathCertifier(const Mesh& static_mesh, const Mesh& moving_mesh,
                             const Eigen::Vector3d& pivot)
    : impl_(std::make_unique<Impl>()) {
  impl_->pivot = pivot;
  impl_->static_mesh = static_mesh;
  impl_->moving_mesh = moving_mesh;
  for (auto& v : impl_->moving_mesh.vertices) v -= pivot;
  impl_->static_model = fcl_bvh(impl_->static_mesh);
  impl_->moving_model = fcl_bvh(impl_->moving_mesh);
  const Mesh& m = impl_->moving_mesh;
  for (const auto& tri : m.triangles)
    for (int k = 0; k < 3; ++k) impl_->radius = std::max(impl_->radius, m.vertices[tri[k]].norm());
}

PathCertifier::~PathCertifier() = default;

double PathCertifier::moving_radius() const {
  return impl_->radius;
}

bool PathCertifier::collides(const Eigen::Isometry3d& pose) const {
  return impl_->collides(pose * Eigen::Translation3d(impl_->pivot));
}

double PathCertifier::distance(const Eigen::Isometry3d& pose) const {
  return impl_->distance(pose * Eigen::Translation3d(impl_->pivot));
}

double PathCertifier::travel(const Pose& a, const Pose& b) const {
  return impl_->travel(impl_->to_pivot(a), impl_->to_pivot(b));
}

CertificationReport PathCertifier::certify(const std::vector<Pose>& path_poses,
                                           const CertifierConfig& config,
                                           const std::atomic<bool>* stop) const {
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<Pose> poses;
  poses.reserve(path_poses.size());
  for (const Pose& p : path_poses) poses.push_back(impl_->to_pivot(p));
  CertificationReport r;
  r.poses = poses.size();
  r.motions = poses.empty() ? 0 : poses.size() - 1;
  r.resolution = config.resolution;
  r.moving_radius = impl_->radius;
  const int n = static_cast<int>(poses.size());
  const int threads = config.threads > 0 ? config.threads : omp_get_max_threads();
  std::vector<double> dist(n, 0.0);
  std::vector<char> hit(n, 0);
  std::uint64_t collisions = 0, distances = 0;
#pragma omp parallel for schedule(dynamic, 8) num_threads(threads) \
    reduction(+ : collisions, distances)
  for (int i = 0; i < n; ++i) {
    if (stop_requested(stop)) continue;
    const Eigen::Isometry3d pose = poses[i].isometry();
    ++collisions;
    if (impl_->collides(pose)) {
      hit[i] = 1;
      continue;
    }
    ++distances;
    dist[i] = impl_->distance(pose);
    hit[i] = !(dist[i] > 0.0);  // touching counts
  }
  const int motions = static_cast<int>(r.motions);
  std::vector<MotionOutcome> outcome(std::max(0, motions));
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (int k = 0; k < motions; ++k) {
    if (stop_requested(stop) || hit[k] || hit[k + 1]) continue;
    outcome[k] = impl_->motion(poses[k], poses[k + 1], dist[k], dist[k + 1], config.resolution);
  }
  r.interrupted = stop_requested(stop);
  for (int i = 0; i < n; ++i) {
    if (hit[i]) {
      ++r.colliding_poses;
      if (r.first_colliding_pose < 0) r.first_colliding_pose = i;
    } else if (dist[i] < r.min_distance) {
      r.min_distance = dist[i];
      r.min_distance_pose = i;
    }
  }
  for (int k = 0; k < motions; ++k) {
    const MotionOutcome& m = outcome[k];
    collisions += m.collisions;
    distances += m.distances;
    if (hit[k] || hit[k + 1]) continue;
    if (!m.free) {
      ++r.colliding_motions;
      if (r.first_colliding_motion < 0) {
        r.first_colliding_motion = k;
        r.first_collision_t = m.hit_t;
      }
      continue;
    }
    (m.discrete ? r.discrete_motions : r.continuous_motions) += 1;
    r.min_certified_bound = std::min(r.min_certified_bound, m.bound);
  }
  r.collision_checks = collisions;
  r.distance_checks = distances;
  if (n > 0 && !hit[0]) {
    const Eigen::Isometry3d first = poses[0].isometry();
    const Mesh& sm = impl_->static_mesh;
    const Mesh& mm = impl_->moving_mesh;
    r.start_nested = (!mm.vertices.empty() && inside(sm, first * mm.vertices[0])) ||
                     (!sm.vertices.empty() && inside(mm, first.inverse() * sm.vertices[0]));
  }
  r.certified = !r.interrupted && n > 0 && r.colliding_poses == 0 && r.colliding_motions == 0 &&
                !r.start_nested;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

nlohmann::json to_json(const CertificationReport& r, double scale) {
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  return {{"certified", r.certified},
          {"interrupted", r.interrupted},
          {"poses", r.poses},
          {"motions", r.motions},
          {"continuous_motions", r.continuous_motions},
          {"discrete_motions", r.discrete_motions},
          {"collision_checks", r.collision_checks},
          {"distance_checks", r.distance_checks},
          {"colliding_poses", r.colliding_poses},
          {"colliding_motions", r.colliding_motions},
          {"first_colliding_pose", r.first_colliding_pose},
          {"first_colliding_motion", r.first_colliding_motion},
          {"first_collision_t", finite(r.first_collision_t)},
          {"start_nested", r.start_nested},
          {"min_distance_normalized", finite(r.min_distance)},
          {"min_distance_input_units", finite(r.min_distance / scale)},
          {"min_distance_pose", r.min_distance_pose},
          {"min_certified_bound_normalized", finite(r.min_certified_bound)},
          {"resolution_normalized", r.resolution},
          {"resolution_input_units", r.resolution / scale},
          {"moving_radius_normalized", r.moving_radius},
          {"seconds", r.seconds}};
}

}  // namespace cmg
