// End-to-end: the `cmg` executable's inspect command, its error exits, what `cmg plan` says of
// meshes that are not closed, and the two levels of `cmg plan`'s help.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>

#include "app/plan_options.h"
#include "models/mesh.h"
#include "tests/help_levels_check.h"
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

// A double-sided box (each triangle twice, both windings) as the static part: inspect says what
// the repair did, in text and JSON, and the sign method of each grid.
TEST(Cli, InspectReportsTheRepair) {
  const auto dir = test::scratch_dir("cli_inspect_repair");
  Mesh box = test::box_mesh({-1, -1, -1}, {1, 1, 1});
  const std::size_t n = box.triangles.size();
  for (std::size_t t = 0; t < n; ++t) {
    const Eigen::Vector3i f = box.triangles[t];
    box.triangles.emplace_back(f[0], f[2], f[1]);
  }
  std::swap(box.triangles[0], box.triangles[n]);  // the first kept copy of one is inward
  write_obj(box, dir / "double.obj");
  write_obj(test::box_mesh({-0.2, -0.2, -0.2}, {0.2, 0.2, 0.2}), dir / "1.obj");
  std::ofstream(dir / "p.json") << R"({"name": "p", "static": {"mesh": "double.obj"},
    "moving": {"mesh": "1.obj", "start": {"position": [3,0,0], "quaternion_wxyz": [1,0,0,0]},
      "goal": {"position": [4,0,0], "quaternion_wxyz": [1,0,0,0]}}})";
  const CliRun text = run("inspect " + (dir / "p.json").string() + kFast, "inspect_repair_text");
  ASSERT_EQ(text.code, 0) << text.err;
  EXPECT_NE(text.out.find("12 opposite-winding twins removed"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("triangles reoriented"), std::string::npos) << text.out;
  EXPECT_NE(text.out.find("sign by ray parity"), std::string::npos) << text.out;
  const CliRun js =
      run("inspect " + (dir / "p.json").string() + " --json" + kFast, "inspect_repair_json");
  ASSERT_EQ(js.code, 0) << js.err;
  const auto j = nlohmann::json::parse(js.out);
  const auto& m = j["meshes"]["static"];
  EXPECT_EQ(m["twin_triangles"].get<int>(), 12);
  EXPECT_TRUE(m["repair"]["changed"].get<bool>());
  EXPECT_GE(m["repair"]["reoriented_triangles"].get<int>(), 1);
  EXPECT_TRUE(m["closed"].get<bool>());
  EXPECT_EQ(m["sign"].get<std::string>(), "ray parity");
  EXPECT_NEAR(m["volume"].get<double>(), 8.0, 1e-9);
  EXPECT_FALSE(j["meshes"]["moving"]["repair"]["changed"].get<bool>());
  EXPECT_EQ(j["sdf"]["static"]["sign"].get<std::string>(), "ray parity");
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
  // A nested list: its inner levels are read by the runtime as well.
  setenv("OMP_NUM_THREADS", "2,100000000", 1);
  const CliRun nested =
      run("plan " + std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json" + kFast, "omp_nested");
  if (before)
    setenv("OMP_NUM_THREADS", saved.c_str(), 1);
  else
    unsetenv("OMP_NUM_THREADS");
  EXPECT_EQ(omp.code, 2);
  EXPECT_NE(omp.err.find("OMP_NUM_THREADS"), std::string::npos) << omp.err;
  EXPECT_EQ(nested.code, 2);
  EXPECT_NE(nested.err.find("100000000 threads"), std::string::npos) << nested.err;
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
// report; an open sheet has no inside (winding number), so plan refuses it before any output,
// while a sphere missing its top is planned with the winding-number sign and a warning.
TEST(Cli, PlanNamesOpenMeshesAndRefusesOnesWithoutAnInside) {
  const auto dir = test::scratch_dir("cli_open_meshes");
  // Without its two top rings: a rim of 24 edges, too long a hole to fill.
  Mesh holey = test::sphere_mesh({0, 0, 0}, 1.0);
  std::erase_if(holey.triangles, [&](const Eigen::Vector3i& t) {
    return holey.vertices[t[0]].z() + holey.vertices[t[1]].z() + holey.vertices[t[2]].z() > 2.55;
  });
  write_obj(holey, dir / "holey.obj");
  Mesh sheet;
  sheet.vertices = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  sheet.triangles = {{0, 1, 2}, {0, 2, 3}};
  write_obj(sheet, dir / "sheet.obj");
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
  EXPECT_NE(warned.err.find("24 open edges"), std::string::npos) << warned.err;
  EXPECT_NE(warned.err.find("winding number"), std::string::npos) << warned.err;
  std::ifstream in(dir / "holey" / "part.path.json");
  ASSERT_TRUE(in);
  const auto report = nlohmann::json::parse(in);
  EXPECT_EQ(report["problem"]["meshes"]["static"]["open_edges"].get<int>(), 24);
  EXPECT_EQ(report["problem"]["meshes"]["static"]["sign"].get<std::string>(), "winding number");
  EXPECT_FALSE(report["problem"]["meshes"]["static"]["watertight"].get<bool>());
  EXPECT_TRUE(report["problem"]["meshes"]["moving"]["watertight"].get<bool>());

  const CliRun refused = run("plan " + instance("sheet.json", "sheet.obj") + " --out " +
                                 (dir / "sheet").string() + plan_args,
                             "open_mesh_refused");
  EXPECT_EQ(refused.code, 2) << refused.err;
  EXPECT_NE(refused.err.find("has no inside"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("sheet.obj"), std::string::npos) << refused.err;
  EXPECT_FALSE(std::filesystem::exists(dir / "sheet"));
}

// `cmg plan --help` is short (the everyday options) and names --help-all, which lists every
// option of the table (app/plan_options.cpp) with its default.
TEST(Cli, PlanHelpShowsEverydayOptionsAndHelpAllEveryOption) {
  CLI::App table;
  PlanOptions options;
  app::add_plan_options(table, options);
  test::expect_help_levels("plan", table, app::plan_everyday_options());
  const test::CmgRun brief = test::run_cmg("plan --help", test::scratch_dir("cli_plan_help"));
  EXPECT_LT(std::count(brief.out.begin(), brief.out.end(), '\n'), 30) << brief.out;
}

// Subcommands without an everyday list take --help-all too: the same options as --help.
TEST(Cli, HelpAllIsAnAliasWhereThereIsNoEverydayList) {
  const auto dir = test::scratch_dir("cli_help_all_alias");
  for (const std::string command : {"inspect", "bench run"}) {
    const test::CmgRun brief = test::run_cmg(command + " --help", dir);
    const test::CmgRun all = test::run_cmg(command + " --help-all", dir);
    ASSERT_EQ(all.code, 0) << command << all.err;
    EXPECT_EQ(test::listed_options(brief.out), test::listed_options(all.out)) << command;
    EXPECT_TRUE(test::listed_options(all.out).count("--help-all")) << command;
  }
}

}  // namespace
}  // namespace cmg
