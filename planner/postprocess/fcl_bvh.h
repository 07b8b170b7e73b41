#pragma once
// FCL 0.7 bounding-volume hierarchy (OBBRSS) of a triangle mesh, for exact mesh-mesh collision
// and distance queries. Included by .cpp files only (FCL stays out of public headers): the strict
// certificate (planner/postprocess/path_certifier.cpp), replay's cross-check
// (sim/fcl_check.cpp), tests.
#include <fcl/fcl.h>

#include <memory>
#include <vector>

#include "models/mesh.h"

namespace cmg {

using FclMeshModel = fcl::BVHModel<fcl::OBBRSSd>;

inline std::shared_ptr<FclMeshModel> fcl_bvh(const Mesh& m) {
  auto model = std::make_shared<FclMeshModel>();
  std::vector<fcl::Vector3d> v(m.vertices.begin(), m.vertices.end());
  std::vector<fcl::Triangle> t;
  t.reserve(m.triangles.size());
  for (const auto& tri : m.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  model->beginModel();
  model->addSubModel(v, t);
  model->endModel();
  return model;
}

}  // namespace cmg
