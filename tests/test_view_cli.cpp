// End-to-end: `cmg view` writes one self-contained HTML page (path, tree), atomically, within
// its size bound; its error exits. The mesh reduction against its triangle budget. The page in
// a browser: viewer/test/viewer_test.mjs (CTest viewer_browser).
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <nlohmann/json.hpp>
#include <regex>

#include "app/view_mesh.h"
#include "models/atomic_file.h"
#include "models/path.h"
#include "models/problem.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

std::pair<int, std::string> cmg_view(const std::string& args) {
  const std::string cmd = std::string(CMG_EXE) + " view " + args + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string output;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) output.append(buf, n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

const std::string kScene = CMG_SOURCE_DIR "/scenes/peg_in_hole.json";
const std::string kSmall = " --sdf-resolution 64 --samples 2000 --no-cache";

// Start, pulled out, goal; with a sidecar naming the scene.
std::filesystem::path write_peg_path(const std::filesystem::path& dir, bool sidecar = true) {
  const Problem problem = load_problem(kScene);
  Path path;
  // Start (0.008 clear of the hole's bottom), lowered within delta of it, pulled out, goal.
  path.poses = {problem.start, problem.start, problem.start, problem.goal};
  path.poses[1].position.z() -= 0.007;
  path.poses[2].position.z() = 1.9;
  const auto file = dir / "peg.path";
  write_path(path, file);
  if (sidecar)
    write_file_atomic(sidecar_file(file),
                      nlohmann::json{{"format", "cmg-path-1"}, {"problem_file", kScene}}.dump());
  return file;
}

nlohmann::json page_data(const std::string& page) {
  const std::string open = "<script type=\"application/json\" id=\"cmg-data\">";
  const auto a = page.find(open), b = page.find("</script>", a);
  if (a == std::string::npos || b == std::string::npos) return nullptr;
  return nlohmann::json::parse(page.substr(a + open.size(), b - a - open.size()));
}

TEST(ViewCli, PathPageIsSelfContained) {
  const auto dir = test::scratch_dir("view_cli");
  const auto path = write_peg_path(dir).string();
  const auto [code, out] = cmg_view(path + " --contacts 8" + kSmall);
  ASSERT_EQ(code, 0) << out;
  // Default output <input>.html and its configuration; nothing else (no temporary files left).
  const auto html = dir / "peg.path.html";
  ASSERT_TRUE(std::filesystem::exists(html)) << out;
  std::set<std::string> files;
  for (const auto& e : std::filesystem::directory_iterator(dir)) files.insert(e.path().filename());
  EXPECT_EQ(files, (std::set<std::string>{"peg.path", "peg.path.json", "peg.path.html",
                                          "peg.path.html.json"}));
  const std::string page = read_file(html);
  EXPECT_LT(page.size(), 5'000'000u);
  EXPECT_GT(page.size(), 400'000u);  // three.js (its bundle, 0.54 MB) is inlined
  // No element loads anything: no src or href at all, no http(s) URL in a script or link.
  EXPECT_FALSE(std::regex_search(page, std::regex(R"(<(script|link|img)[^>]*\s(src|href)\s*=)")));
  EXPECT_FALSE(std::regex_search(page, std::regex(R"((src|href)\s*=\s*["']?https?:)")));
  EXPECT_NE(page.find("default-src 'none'"), std::string::npos);
  EXPECT_NE(page.find("WebGLRenderer"), std::string::npos);
  const auto data = page_data(page);
  ASSERT_TRUE(data.is_object());
  EXPECT_EQ(data["kind"], "path");
  EXPECT_EQ(data["path"].size(), 4u);
  const auto& first = data["contacts"]["first"];
  ASSERT_EQ(first.size(), 5u);
  for (int i = 0; i < 4; ++i) EXPECT_LE(first[i + 1].get<int>() - first[i].get<int>(), 8);
  EXPECT_EQ(first[1], first[0]);  // at the start the peg is 0.008 clear: beyond delta
  EXPECT_EQ(first[2].get<int>() - first[1].get<int>(), 8);  // lowered: many samples in contact
  EXPECT_GT(data["contacts"]["found"].get<int>(), 8);
  EXPECT_FALSE(data.contains("replay"));
  EXPECT_EQ(data["static"]["triangles_shown"], data["static"]["triangles_total"]);
  const auto config = nlohmann::json::parse(read_file(dir / "peg.path.html.json"));
  EXPECT_EQ(config["triangles"], 20000);
  EXPECT_EQ(config["contacts"], 8);

  // A small triangle budget reduces the meshes and says so.
  const auto [rcode, rout] =
      cmg_view(path + " --contacts 0 --triangles 10 --out " + (dir / "r.html").string());
  ASSERT_EQ(rcode, 0) << rout;
  const auto reduced = page_data(read_file(dir / "r.html"));
  EXPECT_LE(reduced["static"]["triangles_shown"].get<int>(), 10);
  EXPECT_GT(reduced["static"]["triangles_total"].get<int>(), 10);
  EXPECT_NE(reduced["static"]["reduction"].get<std::string>().find("vertex clustering"),
            std::string::npos);
  EXPECT_FALSE(reduced.contains("contacts"));
}

TEST(ViewCli, TreePageShowsNodes) {
  const auto dir = test::scratch_dir("view_cli_tree");
  write_file_atomic(dir / "t.tree",
                    "# cmg tree\n-1 0 0 1 0 0 0 1\n0 0 0 1.5 0 0 0 1\n0 0.2 0 1.5 0 0 0 1\n");
  const auto [code, out] = cmg_view((dir / "t.tree").string() + " --problem " + kScene + " --out " +
                                    (dir / "t.html").string());
  ASSERT_EQ(code, 0) << out;
  const auto data = page_data(read_file(dir / "t.html"));
  EXPECT_EQ(data["kind"], "tree");
  EXPECT_EQ(data["tree"]["parents"], (nlohmann::json{-1, 0, 0}));
  EXPECT_TRUE(data["path"].is_null());
}

TEST(ViewCli, TreePageDrawsItsSolvedPath) {
  // plan --tree beside a solved plan: <name>.tree, the report <name>.path.json and <name>.path.
  const auto dir = test::scratch_dir("view_cli_tree_path");
  const auto path = write_peg_path(dir);  // peg.path with its sidecar
  write_file_atomic(
      dir / "peg.path.json",
      nlohmann::json{{"format", "cmg-path-1"}, {"problem_file", kScene}, {"solved", true}}.dump());
  write_file_atomic(dir / "peg.tree", "-1 0 0 1 0 0 0 1\n0 0 0 1.5 0 0 0 1\n");
  const auto [code, out] =
      cmg_view((dir / "peg.tree").string() + " --out " + (dir / "t.html").string());
  ASSERT_EQ(code, 0) << out;
  const auto data = page_data(read_file(dir / "t.html"));
  EXPECT_EQ(data["kind"], "tree");
  EXPECT_EQ(data["tree"]["parents"].size(), 2u);
  ASSERT_TRUE(data["path"].is_array());
  EXPECT_EQ(data["path"].size(), read_path(path).poses.size());
  EXPECT_FALSE(data.contains("replay"));  // a tree's page has no plot
  // An unsolved plan's path file (an older run's) is not drawn.
  write_file_atomic(
      dir / "peg.path.json",
      nlohmann::json{{"format", "cmg-path-1"}, {"problem_file", kScene}, {"solved", false}}.dump());
  ASSERT_EQ(cmg_view((dir / "peg.tree").string() + " --out " + (dir / "t.html").string()).first, 0);
  EXPECT_TRUE(page_data(read_file(dir / "t.html"))["path"].is_null());
}

TEST(ViewCli, BadInputsExitWithCodeTwo) {
  const auto dir = test::scratch_dir("view_cli_bad");
  const auto path = write_peg_path(dir).string();
  auto expect_error = [&](const std::string& args, const std::string& message) {
    const auto [code, out] = cmg_view(args);
    EXPECT_EQ(code, 2) << args << "\n" << out;
    EXPECT_NE(out.find(message), std::string::npos) << args << "\n" << out;
  };
  expect_error((dir / "missing.path").string(), "missing.path");
  const auto lonely = test::scratch_dir("view_cli_lonely");
  const auto bare = write_peg_path(lonely, false).string();
  expect_error(bare, "--problem");
  expect_error(bare, "sidecar");
  EXPECT_FALSE(std::filesystem::exists(bare + ".html"));
  expect_error(path + " --triangles 2", "--triangles");
  expect_error(path + " --deep-fraction -1", "--deep-fraction");
  expect_error(path + " --replay " + (dir / "none.json").string(), "none.json");
  write_file_atomic(dir / "other.replay.json",
                    R"({"delta": 0.005, "poses": [{"source_index": 0, "sdf": 0.1}]})");
  expect_error(path + " --replay " + (dir / "other.replay.json").string(), "another path");
  write_file_atomic(dir / "bad.tree", "-1 0 0 1 0 0 0 1\n5 0 0 1 0 0 0 1\n");
  expect_error((dir / "bad.tree").string() + " --problem " + kScene, "bad.tree:2");
  write_file_atomic(dir / "alone.tree", "-1 0 0 1 0 0 0 1\n");
  expect_error((dir / "alone.tree").string(), "--problem");
}

TEST(ViewMesh, ClusteringMeetsTheBudget) {
  const Mesh sphere = test::sphere_mesh({1, 2, 3}, 0.5, 64, 32);
  ASSERT_GT(sphere.triangles.size(), 3000u);
  const auto same = app::reduce_to_budget(sphere, sphere.triangles.size());
  EXPECT_EQ(same.grid_cells, 0);
  EXPECT_EQ(same.mesh.triangles.size(), sphere.triangles.size());
  for (const std::size_t budget : {1000u, 200u, 40u}) {
    const auto r = app::reduce_to_budget(sphere, budget);
    EXPECT_LE(r.mesh.triangles.size(), budget);
    // The finest grid that fits: not far below the budget, and vertices stay near the sphere.
    EXPECT_GT(r.mesh.triangles.size(), budget / 4) << budget;
    const double cell = 1.0 / r.grid_cells;
    for (const auto& v : r.mesh.vertices)
      EXPECT_NEAR((v - Eigen::Vector3d(1, 2, 3)).norm(), 0.5, std::sqrt(3.0) * cell) << budget;
  }
}

}  // namespace
}  // namespace cmg
