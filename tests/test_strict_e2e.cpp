// End-to-end: `cmg plan --strict` on a generated puzzle whose clearance is tiny but positive. The
// written path is checked by the test's own dense FCL loop (not planner/path_certifier.cpp), at a
// finer step than the certifier's.
#include <fcl/fcl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "models/path.h"
#include "models/problem.h"
#include "tests/strict_fixture.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using Model = fcl::BVHModel<fcl::OBBRSSd>;

std::shared_ptr<Model> bvh(const Mesh& m) {
  auto model = std::make_shared<Model>();
  std::vector<fcl::Vector3d> v(m.vertices.begin(), m.vertices.end());
  std::vector<fcl::Triangle> t;
  for (const auto& tri : m.triangles) t.emplace_back(tri[0], tri[1], tri[2]);
  model->beginModel();
  model->addSubModel(v, t);
  model->endModel();
  return model;
}

// Boolean FCL checks at every pose and every `step` of travel (any point of the moving part)
// along each lerp + slerp motion: the number of colliding checks.
int dense_collisions(const NormalizedProblem& n, const std::vector<Pose>& poses, double step) {
  const auto fixed = bvh(n.static_part), moving = bvh(n.moving_part);
  double radius = 0;
  for (const auto& v : n.moving_part.vertices) radius = std::max(radius, v.norm());
  auto collides = [&](const Pose& p) {
    fcl::CollisionRequestd req;
    fcl::CollisionResultd res;
    fcl::collide(fixed.get(), fcl::Transform3d::Identity(), moving.get(),
                 fcl::Transform3d(p.isometry().matrix()), req, res);
    return res.isCollision();
  };
  int hits = 0;
  for (std::size_t k = 0; k < poses.size(); ++k) {
    hits += collides(poses[k]);
    if (k + 1 == poses.size()) break;
    const Pose &a = poses[k], &b = poses[k + 1];
    const double travel = (b.position - a.position).norm() +
                          radius * a.orientation.angularDistance(b.orientation);
    const int steps = static_cast<int>(std::ceil(travel / step));
    for (int s = 1; s < steps; ++s) hits += collides(interpolate(a, b, double(s) / steps));
  }
  return hits;
}

TEST(StrictPlan, TightPegPathHasNoContactAtAnyPoseOrAlongAnyMotion) {
  const auto dir = test::scratch_dir("strict_plan_peg");
  const test::StrictPlan plan = test::plan_tight_peg(dir);
  ASSERT_EQ(plan.exit_code, 0) << plan.log;
  const nlohmann::json& report = plan.report;
  EXPECT_TRUE(report["solved"].get<bool>());
  EXPECT_TRUE(report["parameters"]["strict"].get<bool>());
  EXPECT_EQ(report["parameters"]["margin"], "auto");
  const auto& cert = report["strict_certificate"];
  ASSERT_TRUE(cert.is_object());
  EXPECT_TRUE(cert["certified"].get<bool>());
  EXPECT_GT(cert["min_distance_normalized"].get<double>(), 0.0);
  // The margin is positive and leaves the puzzle's passage open.
  const double margin = report["strict"]["margin_normalized"].get<double>();
  EXPECT_GT(margin, 0.0);
  const NormalizedProblem n = normalize(load_problem(plan.problem));
  EXPECT_LT(margin, test::kTightPegClearance * n.normalization.scale);
  // The exact repair and exact check are off in strict mode: the certificate is the check.
  EXPECT_TRUE(report["exact_check"].is_null());
  EXPECT_TRUE(report["exact_repair"].is_null());

  const Path path = read_path(plan.path_file);
  std::vector<Pose> poses;
  for (const Pose& p : path.poses) poses.push_back(n.normalization.to_normalized(p));
  EXPECT_EQ(cert["poses"].get<std::size_t>(), poses.size());
  // Four times finer than the certifier's discrete step (1e-3), which it rarely needs.
  EXPECT_EQ(dense_collisions(n, poses, 2.5e-4), 0);
  // The loop sees contacts: the same path with one pose pushed into the hole's wall.
  std::vector<Pose> pushed = poses;
  pushed[1].position.x() += 3 * test::kTightPegClearance * n.normalization.scale;
  EXPECT_GT(dense_collisions(n, pushed, 2.5e-4), 0);
}

}  // namespace
}  // namespace cmg
