// End-to-end: the `cmg` executable's inspect command, its error exits, and what `cmg plan` says of
// meshes that are not closed.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "models/mesh.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

struct CliRun {
  int code;
  std::string out, err;
};

CliRun run(const std::string& args, const std::string& name) {
  const auto dir = test::scratch_dir("cli_" + name);
  const std::string cmd = std::string(CMG_EXE) + " " + args + " >" + (dir / "out").string() +
                          " 2>" + (dir / "err").string();
  const int status = std::system(cmd.c_str());
  auto slurp = [](const std::filesystem::path& f) {
    std::ifstream in(f);
    return std::string(std::istreambuf_iterator<char>(in), {});
  };
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(dir / "out"), slurp(dir / "err")};
}

const std::string kFast = " --sdf-resolution 48 --samples 2000 --no-cache";

TEST(Cli, InspectBuiltInSceneAsJson) {
  const CliRun r =
      run("inspect " + std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json --json" + kFast,
          "inspect_json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_TRUE(j["meshes"]["static"]["watertight"].get<bool>());
  EXPECT_TRUE(j["meshes"]["moving"]["watertight"].get<bool>());
  EXPECT_EQ(j["sdf"]["static"]["dims"].size(), 3u);
  EXPECT_TRUE(j["start"]["valid"].get<bool>());
  EXPECT_TRUE(j["goal"]["valid"].get<bool>());
  EXPECT_GT(j["goal"]["clearance"].get<double>(), 0.1);
  EXPECT_EQ(j["config"]["sdf"]["resolution"].get<int>(), 48);
}

TEST(Cli, InspectHumanSummaryAndHelp) {
  const CliRun r =
      run("inspect " + std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json" + kFast,
          "inspect_text");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("watertight"), std::string::npos);
  EXPECT_NE(r.out.find("start"), std::string::npos);
  const CliRun h = run("inspect --help", "help");
  EXPECT_EQ(h.code, 0);
  EXPECT_NE(h.out.find("--sdf-resolution"), std::string::npos);
  EXPECT_NE(h.out.find("240"), std::string::npos);  // defaults are shown
}

TEST(Cli, BadInputsExitWithCodeTwoAndAClearMessage) {
  const auto dir = test::scratch_dir("cli_bad_inputs");
  EXPECT_EQ(run("inspect " + (dir / "none.json").string(), "missing").code, 2);
  EXPECT_EQ(run("frobnicate", "unknown_cmd").code, 2);
  EXPECT_EQ(run("inspect " + std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json --samples 0",
                "bad_samples")
                .code,
            2);
  std::ofstream(dir / "typo.json")
      << R"({"puzzle": {"type": "peg_in_hole", "parameters": {"clearence": 0.01}}})";
  const CliRun t = run("inspect " + (dir / "typo.json").string() + kFast, "typo");
  EXPECT_EQ(t.code, 2);
  EXPECT_NE(t.err.find("clearence"), std::string::npos) << t.err;
  std::ofstream(dir / "quat.json") << R"({"puzzle": {"type": "peg_in_hole"},
      "moving": {"start": {"position": [0,0,0], "quaternion_wxyz": [1, 1, 0, 0]}}})";
  const CliRun q = run("inspect " + (dir / "quat.json").string() + kFast, "quat");
  EXPECT_EQ(q.code, 2);
  EXPECT_NE(q.err.find("not a unit quaternion"), std::string::npos) << q.err;
  std::ofstream(dir / "empty.obj") << "";
  std::ofstream(dir / "inst.json")
      << R"({"static": {"mesh": "empty.obj"}, "moving": {"mesh": "empty.obj",
      "start": {"position": [0,0,0], "quaternion_wxyz": [1,0,0,0]},
      "goal": {"position": [0,0,0], "quaternion_wxyz": [1,0,0,0]}}})";
  const CliRun e = run("inspect " + (dir / "inst.json").string() + kFast, "empty_mesh");
  EXPECT_EQ(e.code, 2);
  EXPECT_NE(e.err.find("empty"), std::string::npos) << e.err;
  // OMP_NUM_THREADS sets the count of --threads 0: 100000000 crashed plan with SIGSEGV.
  const char* before = std::getenv("OMP_NUM_THREADS");
  const std::string saved = before ? before : "";
  setenv("OMP_NUM_THREADS", "100000000", 1);
  const CliRun omp =
      run("plan " + std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json" + kFast, "omp");
  if (before)
    setenv("OMP_NUM_THREADS", saved.c_str(), 1);
  else
    unsetenv("OMP_NUM_THREADS");
  EXPECT_EQ(omp.code, 2);
  EXPECT_NE(omp.err.find("OMP_NUM_THREADS"), std::string::npos) << omp.err;
}

TEST(Cli, StartInCollisionIsReported) {
  const auto dir = test::scratch_dir("cli_collision_case");
  write_obj(test::box_mesh({-1, -1, -1}, {1, 1, 1}), dir / "0.obj");
  write_obj(test::box_mesh({-0.2, -0.2, -0.2}, {0.2, 0.2, 0.2}), dir / "1.obj");
  std::ofstream(dir / "inst.json") << R"({"static": {"mesh": "0.obj"}, "moving": {"mesh": "1.obj",
      "start": {"position": [0.9,0,0], "quaternion_wxyz": [1,0,0,0]},
      "goal": {"position": [5,0,0], "quaternion_wxyz": [1,0,0,0]}}})";
  const CliRun r = run("inspect " + (dir / "inst.json").string() + " --json" + kFast, "collision");
  EXPECT_EQ(r.code, 1) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_FALSE(j["start"]["valid"].get<bool>());
  EXPECT_NEAR(j["start"]["penetration_input_units"].get<double>(), 0.3, 0.03);
  EXPECT_NE(r.err.find("collision"), std::string::npos);
}

// A sphere missing one triangle (3 open edges of ~800) plans with a warning and its defects in the
// report; a box missing one (3 of ~20) has no inside, so plan refuses it before any output.
TEST(Cli, PlanNamesOpenMeshesAndRefusesOnesWithoutAnInside) {
  const auto dir = test::scratch_dir("cli_open_meshes");
  Mesh holey = test::sphere_mesh({0, 0, 0}, 1.0);
  holey.triangles.erase(holey.triangles.begin() + 40);
  write_obj(holey, dir / "holey.obj");
  Mesh open_box = test::box_mesh({-1, -1, -1}, {1, 1, 1});
  open_box.triangles.pop_back();
  write_obj(open_box, dir / "open_box.obj");
  write_obj(test::box_mesh({-0.2, -0.2, -0.2}, {0.2, 0.2, 0.2}), dir / "1.obj");
  auto instance = [&](const std::string& name, const std::string& static_mesh) {
    std::ofstream(dir / name) << R"({"name": "part", "static": {"mesh": ")" << static_mesh
                              << R"("}, "moving": {"mesh": "1.obj",
      "start": {"position": [3,0,0], "quaternion_wxyz": [1,0,0,0]},
      "goal": {"position": [4,0,0], "quaternion_wxyz": [1,0,0,0]}}})";
    return (dir / name).string();
  };
  const std::string plan_args = " --time-limit 5 --quiet --exact-samples 2000" + kFast;
  const CliRun warned = run("plan " + instance("holey.json", "holey.obj") + " --out " +
                                (dir / "holey").string() + plan_args,
                            "open_mesh_warned");
  EXPECT_EQ(warned.code, 0) << warned.err;
  EXPECT_NE(warned.err.find("warning: static mesh"), std::string::npos) << warned.err;
  EXPECT_NE(warned.err.find("3 open edges"), std::string::npos) << warned.err;
  std::ifstream in(dir / "holey" / "part.path.json");
  ASSERT_TRUE(in);
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["problem"]["meshes"]["static"]["open_edges"].get<int>(), 3);
  EXPECT_FALSE(report["problem"]["meshes"]["static"]["watertight"].get<bool>());
  EXPECT_TRUE(report["problem"]["meshes"]["moving"]["watertight"].get<bool>());

  const CliRun refused = run("plan " + instance("open_box.json", "open_box.obj") + " --out " +
                                 (dir / "open_box").string() + plan_args,
                             "open_mesh_refused");
  EXPECT_EQ(refused.code, 2) << refused.err;
  EXPECT_NE(refused.err.find("not a closed surface"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("open_box.obj"), std::string::npos) << refused.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "open_box"));
}

}  // namespace
}  // namespace cmg
