// Problem files: strict keys, pose validation, normalization round trip.
#include <gtest/gtest.h>

#include <fstream>
#include <limits>

#include "models/error.h"
#include "models/path.h"
#include "models/problem.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using nlohmann::json;

std::filesystem::path write_instance(const std::string& name, const json& j) {
  const auto dir = test::scratch_dir("problem_" + name);
  write_obj(test::box_mesh({-1, -1, -1}, {1, 1, 1}), dir / "0.obj");
  write_obj(test::box_mesh({0, 0, 0}, {0.2, 0.2, 0.2}), dir / "1.obj");
  std::ofstream(dir / "instance.json") << j.dump(2);
  return dir / "instance.json";
}

json good_instance() {
  return json::parse(R"({
    "name": "boxes", "category": "other", "units": "mm",
    "static": {"mesh": "0.obj", "pose": {"position": [0, 0, 0], "quaternion_wxyz": [1, 0, 0, 0]}},
    "moving": {"mesh": "1.obj",
               "start": {"position": [2, 0, 0], "quaternion_wxyz": [1, 0, 0, 0]},
               "goal": {"position": [5, 0, 0], "quaternion_wxyz": [0.7071067811865476, 0, 0, 0.7071067811865476]}},
    "raw_xyzrpy": {"anything": 1}, "notes": ["free text"]})");
}

std::string error_of(const std::filesystem::path& f) {
  try {
    load_problem(f);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(Problem, LoadsInstance) {
  const Problem p = load_problem(write_instance("good", good_instance()));
  EXPECT_EQ(p.name, "boxes");
  EXPECT_EQ(p.static_mesh.triangles.size(), 12u);
  EXPECT_TRUE(p.goal.orientation.isApprox(
      Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ())), 1e-12));
}

TEST(Problem, RejectsUnknownKeysWithTheirName) {
  json j = good_instance();
  j["moving"]["strat"] = j["moving"]["start"];
  const std::string e = error_of(write_instance("typo", j));
  EXPECT_NE(e.find("unknown key \"strat\""), std::string::npos) << e;
  EXPECT_NE(e.find("start"), std::string::npos) << e;  // lists the allowed keys

  json k = good_instance();
  k["static"]["pose"]["quaternion_xyzw"] = {0, 0, 0, 1};
  const std::string e2 = error_of(write_instance("typo2", k));
  EXPECT_NE(e2.find("quaternion_xyzw"), std::string::npos) << e2;
}

TEST(Problem, RejectsBadQuaternionsAndPositions) {
  json j = good_instance();
  j["moving"]["start"]["quaternion_wxyz"] = {0.9, 0, 0, 0};
  std::string e = error_of(write_instance("nonunit", j));
  EXPECT_NE(e.find("not a unit quaternion"), std::string::npos) << e;
  EXPECT_NE(e.find("0.9"), std::string::npos) << e;
  EXPECT_NE(e.find("moving.start"), std::string::npos) << e;

  // JSON has no NaN literal; the reader must still refuse one smuggled in as a string or null.
  j = good_instance();
  j["moving"]["goal"]["quaternion_wxyz"] = {"nan", 0, 0, 0};
  e = error_of(write_instance("nan", j));
  EXPECT_NE(e.find("numbers"), std::string::npos) << e;
  // Finite but far: unchecked, the static part's radius overflows to NaN (commit b86f664).
  j = good_instance();
  j["static"]["pose"]["position"] = {1e308, 0, 0};
  e = error_of(write_instance("far", j));
  EXPECT_NE(e.find("static.pose.position"), std::string::npos) << e;
  EXPECT_NE(e.find("too far from the origin"), std::string::npos) << e;
  j = good_instance();
  j["moving"]["goal"]["position"] = {1, 2};
  e = error_of(write_instance("short", j));
  EXPECT_NE(e.find("array of 3"), std::string::npos) << e;
  j = good_instance();
  j["moving"]["goal"]["position"] = {std::numeric_limits<double>::quiet_NaN(), 2,
                                     3};  // written as null
  e = error_of(write_instance("nan2", j));
  EXPECT_FALSE(e.empty());
}

TEST(Problem, MissingPiecesAreNamed) {
  json j = good_instance();
  j["moving"].erase("goal");
  EXPECT_NE(error_of(write_instance("nogoal", j)).find("missing key \"goal\""), std::string::npos);
  j = good_instance();
  j["static"]["mesh"] = "nothere.obj";
  EXPECT_NE(error_of(write_instance("nomesh", j)).find("nothere.obj"), std::string::npos);
  const auto dir = test::scratch_dir("problem_badjson");
  std::ofstream(dir / "instance.json") << "{ not json";
  EXPECT_NE(error_of(dir / "instance.json").find("not valid JSON"), std::string::npos);
  EXPECT_NE(error_of(dir / "absent.json").find("not found"), std::string::npos);
}

// Poses so far from the assembly that single-precision checks lose them: a goal at 1e30 used to
// plan a "re-validated" two-pose path (the step count overflowed). Also a number JSON cannot hold.
TEST(Problem, RejectsPosesTooFarForTheCollisionChecks) {
  auto normalize_error = [](const json& j, const std::string& name) {
    try {
      normalize(load_problem(write_instance(name, j)));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  json j = good_instance();
  j["moving"]["goal"]["position"] = {1000, 0, 0};  // about 400 assembly radii: allowed
  EXPECT_EQ(normalize_error(j, "far_ok"), "");
  j["moving"]["goal"]["position"] = {1e11, 0, 0};  // within kMaxCoordinate, beyond the limit
  std::string e = normalize_error(j, "far_goal");
  EXPECT_NE(e.find("the goal is"), std::string::npos) << e;
  EXPECT_NE(e.find("assembly radii"), std::string::npos) << e;
  j = good_instance();
  j["moving"]["start"]["position"] = {1e6, 0, 0};  // both parts tiny against the pair's extent
  e = normalize_error(j, "far_start");
  EXPECT_NE(e.find("static part"), std::string::npos) << e;
  const auto dir = test::scratch_dir("problem_overflow");
  std::ofstream(dir / "instance.json")
      << good_instance().dump().replace(good_instance().dump().find("[5,0,0]"), 7, "[1e400,0,0]");
  e = error_of(dir / "instance.json");
  EXPECT_NE(e.find("not valid JSON"), std::string::npos) << e;
}

TEST(Problem, NormalizationFitsUnitSphereAndRoundTrips) {
  json j = good_instance();
  j["static"]["pose"] = {{"position", {1, 2, 3}}, {"quaternion_wxyz", {0.5, 0.5, 0.5, 0.5}}};
  j["moving"]["start"] = {{"position", {3, 2, 3}}, {"quaternion_wxyz", {0.8, 0.6, 0, 0}}};
  const Problem p = load_problem(write_instance("norm", j));
  const NormalizedProblem n = normalize(p);
  double radius = 0;
  for (const auto& v : n.static_part.vertices) radius = std::max(radius, v.norm());
  const Mesh moving_at_start = n.moving_part.transformed(n.start.isometry());
  for (const auto& v : moving_at_start.vertices) radius = std::max(radius, v.norm());
  EXPECT_NEAR(radius, 1.0, 1e-12);
  // Moving part is centred at its centroid.
  EXPECT_LT(n.moving_part.centroid().norm(), 1e-12);
  // Every moving vertex maps to the same world point through both routes.
  const Mesh world_start = p.moving_mesh.transformed(p.start.isometry());
  for (std::size_t v = 0; v < world_start.vertices.size(); ++v) {
    const Eigen::Vector3d back =
        moving_at_start.vertices[v] / n.normalization.scale + n.normalization.center;
    EXPECT_LT((back - world_start.vertices[v]).norm(), 1e-12);
  }
  const Pose round = n.normalization.to_world(n.goal);
  EXPECT_LT((round.position - p.goal.position).norm(), 1e-12);
  EXPECT_TRUE(round.orientation.isApprox(p.goal.orientation, 1e-12));
}

TEST(PathSidecar, ProblemFileResolvesRelativeToTheSidecarAndIsRequired) {
  const auto path_file = std::filesystem::path("/data/runs/a.path");
  EXPECT_EQ(sidecar_problem_file({{"problem_file", "../p/instance.json"}}, path_file),
            std::filesystem::path("/data/runs/../p/instance.json"));
  EXPECT_EQ(sidecar_problem_file({{"problem_file", "/abs/instance.json"}}, path_file),
            std::filesystem::path("/abs/instance.json"));
  for (const json& bad : {json::object(), json{{"problem_file", 3}}, json::array()}) {
    try {
      sidecar_problem_file(bad, path_file, "; or pass --problem");
      ADD_FAILURE() << bad.dump();
    } catch (const InputError& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("/data/runs/a.path.json"), std::string::npos) << m;
      EXPECT_NE(m.find("or pass --problem"), std::string::npos) << m;
    }
  }
}

}  // namespace
}  // namespace cmg
