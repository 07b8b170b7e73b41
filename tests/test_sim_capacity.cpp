// Capacities never decide a verdict: two boxes of many small convex pieces resting face on face
// (thousands of contact pairs, more than MuJoCo's contact buffer is first sized for) replay to a
// pass with every contact counted, kinematically and dynamically.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <memory>

#include "models/problem.h"
#include "sim/replay.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using Eigen::Vector3d;

// Box [lo, hi] whose top face (z = hi) is an n x n grid of squares; the sides are n x 1 strips
// and the bottom a fan from its centre, so that with two triangles per convex piece nearly all
// pieces lie on the top face.
Mesh tiled_top_box(const Vector3d& lo, const Vector3d& hi, int n) {
  Mesh m;
  auto xy = [&](int i, int j) {
    return Eigen::Vector2d(lo.x() + (hi.x() - lo.x()) * i / n, lo.y() + (hi.y() - lo.y()) * j / n);
  };
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= n; ++i) m.vertices.emplace_back(xy(i, j).x(), xy(i, j).y(), hi.z());
  auto top = [&](int i, int j) { return j * (n + 1) + i; };
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < n; ++i) {
      m.triangles.emplace_back(top(i, j), top(i + 1, j), top(i + 1, j + 1));
      m.triangles.emplace_back(top(i, j), top(i + 1, j + 1), top(i, j + 1));
    }
  // The perimeter counter-clockwise seen from above, with a bottom vertex under each point.
  std::vector<std::pair<int, int>> ring;
  for (int i = 0; i < n; ++i) ring.emplace_back(i, 0);
  for (int j = 0; j < n; ++j) ring.emplace_back(n, j);
  for (int i = n; i > 0; --i) ring.emplace_back(i, n);
  for (int j = n; j > 0; --j) ring.emplace_back(0, j);
  const int first_bottom = static_cast<int>(m.vertices.size());
  for (const auto& [i, j] : ring) m.vertices.emplace_back(xy(i, j).x(), xy(i, j).y(), lo.z());
  const int centre = static_cast<int>(m.vertices.size());
  m.vertices.emplace_back(0.5 * (lo.x() + hi.x()), 0.5 * (lo.y() + hi.y()), lo.z());
  const int k = static_cast<int>(ring.size());
  for (int a = 0; a < k; ++a) {
    const int b = (a + 1) % k;
    const int ta = top(ring[a].first, ring[a].second), tb = top(ring[b].first, ring[b].second);
    const int ba = first_bottom + a, bb = first_bottom + b;
    m.triangles.emplace_back(ta, ba, bb);
    m.triangles.emplace_back(ta, bb, tb);
    m.triangles.emplace_back(centre, bb, ba);
  }
  return m;
}

constexpr double kGap = 0.001;  // input units between the faces

// A tall static box and a flat moving box on it, tiled faces against each other `gap` apart.
Problem face_on_face_problem(int tiles, double gap) {
  Problem p;
  p.name = std::string("face_on_face");
  p.units = std::string("m");
  p.static_mesh = tiled_top_box({-0.15, -0.15, -1.3}, {0.15, 0.15, 0.0}, tiles);
  // Tiled face down: the same box turned over about x (its mesh frame has the face at z = 0).
  const Eigen::Isometry3d flip(Eigen::AngleAxisd(M_PI, Vector3d::UnitX()));
  p.moving_mesh = tiled_top_box({-0.15, -0.15, -0.1}, {0.15, 0.15, 0.0}, tiles).transformed(flip);
  p.start.position = {0, 0, gap};
  p.goal.position = {0.05, 0, 0.6};
  return p;
}

const PreparedProblem& prepared(int tiles = 16, double gap = kGap) {
  static std::map<std::pair<int, double>, std::unique_ptr<PreparedProblem>> cache;
  auto& p = cache[{tiles, gap}];
  if (!p) {
    SetupConfig s;
    s.sdf.resolution = 64;
    s.samples = 6000;
    p = std::make_unique<PreparedProblem>(prepare_problem(face_on_face_problem(tiles, gap), s));
  }
  return *p;
}

sim::ReplayConfig config() {
  static const auto dir = test::shared_cache_dir("sim_capacity_cache");
  sim::ReplayConfig c;
  c.cache_dir = dir;
  c.decomposition.max_patch_triangles = 2;  // one convex piece per grid square
  return c;
}

// Slides along the faces, then lifts off to the goal.
Path slide_and_lift(const PreparedProblem& pp) {
  const Problem& p = pp.problem;
  Pose slid = p.start;
  slid.position.x() = p.goal.position.x();
  return Path{{p.start, slid, p.goal}};
}

TEST(SimCapacity, TiledBoxesAreClosed) {
  const Problem p = face_on_face_problem(16, kGap);
  EXPECT_NEAR(p.static_mesh.volume(), 0.3 * 0.3 * 1.3, 1e-9);
  EXPECT_NEAR(p.moving_mesh.volume(), 0.3 * 0.3 * 0.1, 1e-9);
}

// Contacts at `pose` (normalized) in a model whose buffer holds 100 times more than needed.
sim::ContactSummary reference_contacts(const PreparedProblem& p, const sim::ReplayConfig& c,
                                       const Pose& pose) {
  const auto ds = sim::decompose_cached(p.normalized.static_part, c.decomposition, c.cache_dir);
  const auto dm = sim::decompose_cached(p.normalized.moving_part, c.decomposition, c.cache_dir);
  sim::MjcfConfig big = c.mjcf;
  big.nconmax = 100 * static_cast<int>(ds.pieces.size() * dm.pieces.size() / 100 + 1);
  const sim::MjcfScene scene = sim::make_mjcf(ds.pieces, dm.pieces, pose, 1.0, big, "");
  const sim::MujocoModel model(scene.xml);
  sim::MujocoKinematic kin(model);
  return kin.check(pose);
}

TEST(SimCapacity, FaceOnFaceContactsDoNotOverflowTheVerdict) {
  const auto& p = prepared();
  const sim::ReplayReport r = sim::replay_path(p, slide_and_lift(p), config());
  EXPECT_EQ(r.verdict, "pass") << sim::summary(r);
  for (const auto& f : r.failures) EXPECT_EQ(f.find("overflow"), std::string::npos) << f;
  ASSERT_FALSE(r.poses.empty());
  // More contacts than the first buffer holds, which were all counted after all.
  const sim::PoseCheck& first = r.poses.front();
  EXPECT_GT(first.contacts, r.capacity.initial_nconmax)
      << "the fixture no longer overflows the first contact buffer";
  EXPECT_GE(r.capacity.rebuilds, 1);
  EXPECT_GT(r.capacity.rechecked_poses, 0);
  EXPECT_GE(r.scene.nconmax, first.contacts);
  int most = 0;
  for (const auto& pc : r.poses) most = std::max(most, pc.contacts);
  EXPECT_EQ(r.capacity.most_contacts, most);
  const sim::ContactSummary ref = reference_contacts(p, config(), first.pose);
  EXPECT_FALSE(ref.overflow);
  EXPECT_EQ(first.contacts, ref.contacts);
  EXPECT_EQ(ref.found, ref.contacts);
  EXPECT_EQ(first.mujoco, ref.min_dist);
  EXPECT_NEAR(first.mujoco, kGap * r.scale, 1e-6);  // the gap between the faces
  const auto j = sim::to_json(r);
  EXPECT_EQ(j["mujoco"]["initial_nconmax"], r.capacity.initial_nconmax);
  EXPECT_EQ(j["mujoco"]["nconmax"], r.scene.nconmax);
  EXPECT_EQ(j["mujoco"]["most_contacts"], most);
  std::printf("%s", sim::summary(r).c_str());
}

// The faces 0.0002 apart and gravity (100 units/s^2) pulling the part down onto them: every tile
// pair pushes back in the dynamic run. Started with room for 20 contacts and 50 constraint rows,
// the run grows both and ends exactly as a run with room for all of them from the start. (Faces
// pressed into each other instead would stop FCL: its EPA asserts on coplanar overlapping pieces.)
TEST(SimCapacity, DynamicRunGrowsItsBuffersToTheContacts) {
  const auto& p = prepared(8, 0.0002);
  sim::ReplayConfig small = config();
  small.dynamic = true;
  small.point_depth.area_samples = 0;
  small.mjcf.nconmax = 20;
  small.mjcf.njmax = 50;
  small.mjcf.gravity = 100;
  const sim::ReplayReport r = sim::replay_path(p, slide_and_lift(p), small);
  EXPECT_EQ(r.verdict, "pass") << sim::summary(r);
  const sim::DynamicResult& d = r.dynamic;
  ASSERT_TRUE(d.ran);
  EXPECT_EQ(d.contact_overflows, 0);
  EXPECT_GE(d.capacity_rebuilds, 2);
  EXPECT_GT(d.most_constraint_rows, 50);
  EXPECT_GT(d.most_contacts, 20);
  EXPECT_GE(d.njmax, d.most_constraint_rows);
  EXPECT_GE(d.nconmax, d.most_contacts);
  EXPECT_GT(r.capacity.rebuilds, 0);  // the kinematic model grew too

  sim::ReplayConfig big = small;
  big.mjcf.nconmax = 4 * d.nconmax;
  big.mjcf.njmax = d.njmax;
  const sim::ReplayReport b = sim::replay_path(p, slide_and_lift(p), big);
  EXPECT_EQ(b.dynamic.capacity_rebuilds, 0);
  EXPECT_EQ(b.dynamic.steps, d.steps);
  EXPECT_EQ(b.dynamic.max_penetration, d.max_penetration);
  EXPECT_EQ(b.dynamic.max_contact_force, d.max_contact_force);
  EXPECT_EQ(b.dynamic.final_pose.position, d.final_pose.position);
  EXPECT_EQ(b.dynamic.most_constraint_rows, d.most_constraint_rows);
  EXPECT_EQ(b.capacity.rebuilds, 0);
  for (std::size_t i = 0; i < r.poses.size(); ++i) {
    EXPECT_EQ(b.poses[i].contacts, r.poses[i].contacts) << i;
    EXPECT_EQ(b.poses[i].mujoco, r.poses[i].mujoco) << i;
  }
  std::printf("%s", sim::summary(r).c_str());
  std::printf("dynamic: %d rebuilds, nconmax %d, njmax %d, most contacts %d, most rows %d\n",
              d.capacity_rebuilds, d.nconmax, d.njmax, d.most_contacts, d.most_constraint_rows);
}

}  // namespace
}  // namespace cmg
