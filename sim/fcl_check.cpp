#include "sim/fcl_check.h"

#include <fcl/fcl.h>

#include <algorithm>
#include <limits>

#include "planner/postprocess/fcl_bvh.h"
#include "sim/box_tree.h"

namespace cmg::sim {
namespace {

std::shared_ptr<fcl::Convexd> convex(const ConvexPiece& p) {
  auto v = std::make_shared<std::vector<fcl::Vector3d>>(p.vertices.begin(), p.vertices.end());
  auto f = std::make_shared<std::vector<int>>();
  f->reserve(4 * p.faces.size());
  for (const auto& face : p.faces) f->insert(f->end(), {3, face[0], face[1], face[2]});
  return std::make_shared<fcl::Convexd>(v, static_cast<int>(p.faces.size()), f);
}

Eigen::AlignedBox3d transformed_box(const Eigen::AlignedBox3d& b, const Eigen::Isometry3d& t) {
  Eigen::AlignedBox3d out;
  for (int k = 0; k < 8; ++k)
    out.extend(t * b.corner(static_cast<Eigen::AlignedBox3d::CornerType>(k)));
  return out;
}

}  // namespace

struct FclChecker::Impl {
  std::shared_ptr<FclMeshModel> static_mesh, moving_mesh;
  std::vector<ConvexPiece> moving_pieces;
  std::vector<std::shared_ptr<fcl::Convexd>> static_convex, moving_convex;
  BoxTree tree;  ///< over the static pieces' boxes
};

FclChecker::FclChecker(const Mesh& static_mesh, const Mesh& moving_mesh,
                       const std::vector<ConvexPiece>& static_pieces,
                       const std::vector<ConvexPiece>& moving_pieces)
    : impl_(std::make_unique<Impl>()) {
  impl_->static_mesh = fcl_bvh(static_mesh);
  impl_->moving_mesh = fcl_bvh(moving_mesh);
  impl_->moving_pieces = moving_pieces;
  for (const auto& p : static_pieces) impl_->static_convex.push_back(convex(p));
  for (const auto& p : moving_pieces) impl_->moving_convex.push_back(convex(p));
  std::vector<Eigen::AlignedBox3d> boxes;
  for (const auto& p : static_pieces) boxes.push_back(p.box);
  impl_->tree = BoxTree(std::move(boxes));
}

FclChecker::~FclChecker() = default;

FclResult FclChecker::check(const Eigen::Isometry3d& pose) const {
  const Impl& m = *impl_;
  const fcl::Transform3d identity = fcl::Transform3d::Identity();
  const fcl::Transform3d tf(pose.matrix());
  FclResult r;
  fcl::CollisionRequestd creq;
  fcl::CollisionResultd cres;
  fcl::collide(m.static_mesh.get(), identity, m.moving_mesh.get(), tf, creq, cres);
  if (!cres.isCollision()) {
    fcl::DistanceRequestd dreq;  // exact (a 1% relative tolerance was not faster)
    fcl::DistanceResultd dres;
    fcl::distance(m.static_mesh.get(), identity, m.moving_mesh.get(), tf, dreq, dres);
    r.value = dres.min_distance;
    return r;
  }
  r.overlapping = true;
  // GST_LIBCCD: GJK + EPA gives a signed distance for convex pairs (GST_INDEP asserts in 0.7).
  fcl::DistanceRequestd sreq(false, true, 1e-6, 1e-6, 1e-7, fcl::GST_LIBCCD);
  double deepest = std::numeric_limits<double>::infinity();
  for (std::size_t j = 0; j < m.moving_pieces.size(); ++j) {
    const auto box = transformed_box(m.moving_pieces[j].box, pose);
    m.tree.query(box, [&](int i) {
      fcl::DistanceResultd sres;
      fcl::distance(m.static_convex[i].get(), identity, m.moving_convex[j].get(), tf, sreq, sres);
      ++r.pairs;
      deepest = std::min(deepest, sres.min_distance);
    });
  }
  // The meshes touch although no piece pair overlaps: only possible within the pieces' fidelity.
  r.value = std::min(deepest, 0.0);
  return r;
}

}  // namespace cmg::sim
