#include "planner/search/disassembly_test.h"

#include <ccd/ccd.h>

#include <limits>

#include "models/error.h"

namespace cmg {

namespace {

std::vector<Eigen::Vector3d> used_vertices(const Mesh& m) {
  std::vector<char> used(m.vertices.size(), 0);
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k) used[t[k]] = 1;
  std::vector<Eigen::Vector3d> out;
  for (std::size_t i = 0; i < used.size(); ++i)
    if (used[i]) out.push_back(m.vertices[i]);
  return out;
}

void bounding_sphere(const std::vector<Eigen::Vector3d>& v, Eigen::Vector3d& c, double& r) {
  Eigen::AlignedBox3d box;
  for (const auto& p : v) box.extend(p);
  c = box.center();
  r = 0;
  for (const auto& p : v) r = std::max(r, (p - c).norm());
}

// A vertex set under a pose, as libccd sees it: its support point is the vertex furthest along
// the direction, which is the support point of its convex hull.
struct PosedPoints {
  const std::vector<Eigen::Vector3d>* points;
  Eigen::Isometry3d pose;
  Eigen::Vector3d centre;  ///< world frame
};

void support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const auto& o = *static_cast<const PosedPoints*>(obj);
  // Search in the points' own frame: d_local = R^T d.
  const Eigen::Vector3d d =
      o.pose.linear().transpose() * Eigen::Vector3d(ccdVec3X(dir), ccdVec3Y(dir), ccdVec3Z(dir));
  double best = -std::numeric_limits<double>::infinity();
  const Eigen::Vector3d* arg = &o.points->front();
  for (const auto& p : *o.points) {
    const double s = p.dot(d);
    if (s > best) {
      best = s;
      arg = &p;
    }
  }
  const Eigen::Vector3d w = o.pose * *arg;
  ccdVec3Set(out, w.x(), w.y(), w.z());
}

void centre(const void* obj, ccd_vec3_t* out) {
  const auto& o = *static_cast<const PosedPoints*>(obj);
  ccdVec3Set(out, o.centre.x(), o.centre.y(), o.centre.z());
}

}  // namespace

DisassemblyTest::DisassemblyTest(const Mesh& static_part, const Mesh& moving_part)
    : static_vertices_(used_vertices(static_part)), moving_vertices_(used_vertices(moving_part)) {
  if (static_vertices_.empty() || moving_vertices_.empty())
    throw InputError("disassembly test: a part has no triangles");
  bounding_sphere(static_vertices_, static_centre_, static_radius_);
  bounding_sphere(moving_vertices_, moving_centre_, moving_radius_);
  for (const auto& p : static_vertices_) static_box_.extend(p);
}

bool DisassemblyTest::hulls_disjoint(const Eigen::Isometry3d& pose) const {
  const Eigen::Vector3d mc = pose * moving_centre_;
  if ((mc - static_centre_).norm() > static_radius_ + moving_radius_) return true;
  PosedPoints a{&static_vertices_, Eigen::Isometry3d::Identity(), static_centre_};
  PosedPoints b{&moving_vertices_, pose, mc};
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = support;
  ccd.support2 = support;
  ccd.center1 = centre;
  ccd.center2 = centre;
  ccd.max_iterations = 500;
  ccd.epa_tolerance = 1e-9;
  ccd.mpr_tolerance = 1e-9;
  ccd.dist_tolerance = 1e-9;
  return ccdGJKIntersect(&a, &b, &ccd) == 0;
}

bool DisassemblyTest::box_contains(const Eigen::Isometry3d& pose) const {
  Eigen::AlignedBox3d moving;
  for (const auto& p : moving_vertices_) moving.extend(pose * p);
  return static_box_.contains(moving) || moving.contains(static_box_);
}

bool DisassemblyTest::disassembled(const Eigen::Isometry3d& pose) const {
  return !box_contains(pose) && hulls_disjoint(pose);
}

}  // namespace cmg
