// End-to-end: `cmg plan` on the built-in puzzles, the written path re-validated independently.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <array>
#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <thread>

#include "models/path.h"
#include "models/problem.h"
#include "planner/geometry/problem_setup.h"
#include "planner/postprocess/path_tools.h"
#include "planner/search/rrt_planner.h"
#include "tests/sanitizer_skip.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

int run(const std::string& args) {
  const int status = std::system((std::string(CMG_EXE) + " " + args + " > /dev/null 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string slurp(const std::filesystem::path& f) {
  std::ifstream in(f, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

const std::string kSetup = " --sdf-resolution 128 --no-cache --quiet --time-limit 120";

void expect_solves(const std::string& scene, std::uint64_t seed) {
  const auto dir = test::scratch_dir("plan_" + scene + "_" + std::to_string(seed));
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/" + scene + ".json";
  ASSERT_EQ(run("plan " + problem + " --seed " + std::to_string(seed) + " --out " + dir.string() +
                kSetup),
            0);
  const auto path_file = dir / (scene + ".path");
  const auto report = nlohmann::json::parse(slurp(sidecar_file(path_file)));
  EXPECT_TRUE(report["solved"].get<bool>());
  EXPECT_FALSE(report["interrupted"].get<bool>());
  EXPECT_EQ(report["planner"], "cmg");
  EXPECT_EQ(report["seed"].get<std::uint64_t>(), seed);
  EXPECT_EQ(report["path_file"].get<std::string>(), path_file.string());
  EXPECT_GT(report["planning_time_s"].get<double>(), 0.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "config.json"));
  EXPECT_EQ(report["parameters"]["workspace_rule"], "auto");

  // Independent check: reload the problem, read the written path back in input units, and
  // re-validate it at a finer resolution than the planner used.
  SetupConfig sc;
  sc.sdf.resolution = 128;
  PreparedProblem p = prepare_problem(load_problem(problem), sc);
  const Path path = read_path(path_file);
  ASSERT_GE(path.poses.size(), 2u);
  const auto& norm = p.normalized.normalization;
  EXPECT_DOUBLE_EQ(
      report["parameters"]["workspace"].get<double>(),
      auto_workspace(pose_to_config(p.normalized.start), pose_to_config(p.normalized.goal)));
  std::vector<Pose> normalized;
  for (const auto& pose : path.poses) normalized.push_back(norm.to_normalized(pose));
  EXPECT_LT((normalized.front().position - p.normalized.start.position).norm(), 1e-9);
  EXPECT_LT((normalized.back().position - p.normalized.goal.position).norm(), 1e-9);
  const Revalidation rv = revalidate(normalized, *p.oracle, 0.0005);
  EXPECT_TRUE(rv.valid) << "min clearance " << rv.min_clearance;
  EXPECT_NEAR(report["max_penetration"].get<double>(),
              std::max(0.0, -rv.min_clearance) / norm.scale, 2e-3 / norm.scale);

  // The exact check of the deep poses (planner/geometry/exact_depth.h; its kernel has its own
  // tests).
  const auto& ec = report["exact_check"];
  ASSERT_TRUE(ec.is_object());
  EXPECT_EQ(ec["area_samples"].get<int>(), 100000);
  EXPECT_LE(ec["poses_checked"].get<std::size_t>(), path.poses.size());
  const double exact = ec["max_penetration"].get<double>();
  EXPECT_GE(exact, 0.0);
  // Beyond delta at a pose, or at an interpolant of the repair's last edge scans.
  const double delta = p.oracle->config().delta;
  const auto& deepest = report["exact_repair"]["deepest_interpolant"];
  EXPECT_EQ(ec["interpolant_beyond_delta"].get<bool>(),
            !deepest.is_null() && deepest.get<double>() * norm.scale < -delta);
  EXPECT_EQ(ec["within_delta"].get<bool>(),
            exact * norm.scale < delta && !ec["interpolant_beyond_delta"].get<bool>());
  EXPECT_TRUE(ec["within_delta"].get<bool>());  // `solved` (above) requires it
  if (ec["poses_checked"].get<std::size_t>() > 0) {
    EXPECT_LT(ec["worst_pose"].get<std::size_t>(), path.poses.size());
  }
  // The exact repair (default target 0.9) ran before the checks above.
  const auto& er = report["exact_repair"];
  ASSERT_TRUE(er.is_object());
  EXPECT_EQ(er["target"].get<double>(), 0.9);
  EXPECT_LE(er["repaired"].get<std::size_t>(), er["flagged"].get<std::size_t>());
  EXPECT_LE(er["flagged"].get<std::size_t>(), er["poses_checked"].get<std::size_t>());
}

// trrrt is TR-RRT as published (its own extension); cmg --sampler uniform is the ablation that
// keeps our extension. Both resolve to what config.json says, and they grow different trees.
TEST(PlanE2E, TrrrtIsTrRrtAsPublishedAndTheUniformAblationIsCmg) {
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json";
  auto config_of = [&](const std::string& name, const std::string& args) {
    const auto dir = test::scratch_dir("plan_names_" + name);
    // config.json is written before the search: its outcome does not matter here.
    const int code =
        run("plan " + problem + args + " --seed 2 --time-limit 0.001 --max-steps 1 --out " +
            dir.string() + " --sdf-resolution 64 --no-cache --quiet --exact-samples 0");
    EXPECT_TRUE(code == 0 || code == 1) << code;
    return nlohmann::json::parse(slurp(dir / "config.json"))["parameters"];
  };
  const auto tr = config_of("trrrt", " --planner trrrt");
  EXPECT_EQ(tr["planner"], "trrrt");
  EXPECT_FALSE(tr["extend"]["tangent_cone"].get<bool>());
  EXPECT_EQ(tr["extend"]["retraction"], "adam");
  EXPECT_EQ(tr["extend"]["clustering"], "kmeans");
  const auto ab = config_of("uniform", " --sampler uniform");
  EXPECT_EQ(ab["planner"], "cmg");
  EXPECT_EQ(ab["sampler"], "uniform");
  EXPECT_TRUE(ab["extend"]["tangent_cone"].get<bool>());
  EXPECT_EQ(ab["extend"]["retraction"], "gauss-newton-adam");
  EXPECT_EQ(ab["extend"]["clustering"], "greedy");
  // trrrt's extension is a default, not a lock: an option still changes it.
  const auto tr_gn = config_of("trrrt_gn", " --planner trrrt --retraction gauss-newton");
  EXPECT_EQ(tr_gn["extend"]["retraction"], "gauss-newton");
  // The sampler options of the boxes mean nothing to uniform sampling: refused.
  const std::string quick = " --time-limit 5 --no-cache --sdf-resolution 64";
  EXPECT_EQ(run("plan " + problem + " --sampler uniform --initial-refines 3" + quick), 2);
  EXPECT_EQ(run("plan " + problem + " --planner trrrt --sampler uniform" + quick), 2);
  EXPECT_EQ(run("plan " + problem + " --sampler boxes" + quick), 2);
}

TEST(PlanE2E, PegInHoleSeveralSeeds) {
  for (std::uint64_t seed : {1, 2, 3}) expect_solves("peg_in_hole", seed);
}

TEST(PlanE2E, RingOnRodSeveralSeeds) {
  for (std::uint64_t seed : {1, 2, 3}) expect_solves("ring_on_rod", seed);
}

TEST(PlanE2E, SameSeedSamePathForAnyThreadCount) {
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  const auto a = test::scratch_dir("plan_det_a"), b = test::scratch_dir("plan_det_b");
  ASSERT_EQ(run("plan " + problem + " --seed 7 --threads 1 --out " + a.string() + kSetup), 0);
  ASSERT_EQ(run("plan " + problem + " --seed 7 --threads 2 --out " + b.string() + kSetup), 0);
  EXPECT_EQ(slurp(a / "ring_on_rod.path"), slurp(b / "ring_on_rod.path"));
}

// Plans ring_on_rod with `options` on 1 and 2 threads; returns the 1-thread run's config.json.
nlohmann::json expect_same_path_on_one_and_two_threads(const std::string& options,
                                                       const std::string& tag) {
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  const auto a = test::scratch_dir(tag + "_a"), b = test::scratch_dir(tag + "_b");
  EXPECT_EQ(run("plan " + problem + options + " --threads 1 --out " + a.string() + kSetup), 0);
  EXPECT_EQ(run("plan " + problem + options + " --threads 2 --out " + b.string() + kSetup), 0);
  EXPECT_EQ(slurp(a / "ring_on_rod.path"), slurp(b / "ring_on_rod.path"));
  return nlohmann::json::parse(slurp(a / "config.json"));
}

TEST(PlanE2E, FrontierExpansionIsDeterministicForAnyThreadCount) {
  // --local-fraction picks nodes from the cell index, which is filled in insertion order.
  const auto config = expect_same_path_on_one_and_two_threads(
      " --seed 3 --local-fraction 0.5 --local-cell 0.1", "plan_local");
  EXPECT_EQ(config["parameters"]["local_fraction"].get<double>(), 0.5);
}

TEST(PlanE2E, ManifoldProjectionIsDeterministicForAnyThreadCount) {
  // The projections run inside the parallel round, each on its own sample.
  const auto config =
      expect_same_path_on_one_and_two_threads(" --seed 3 --manifold-steps 5", "plan_manifold");
  EXPECT_EQ(config["parameters"]["manifold_steps"].get<int>(), 5);
}

TEST(PlanE2E, LazyEdgesAreDeterministicForAnyThreadCount) {
  const auto config =
      expect_same_path_on_one_and_two_threads(" --seed 3 --lazy-edges true", "plan_lazy");
  EXPECT_TRUE(config["parameters"]["lazy_edges"].get<bool>());
}

TEST(PlanE2E, OracleFrameNeighbourIndexIsDeterministicAndBadFramesAreRefused) {
  // --neighbor-frame oracle: the index is never re-expressed at a rotation; nodes are found in
  // the boxes' chart and extended in the rotated one (with lazy edges, cut nodes are parked).
  auto config = expect_same_path_on_one_and_two_threads(" --seed 3 --neighbor-frame oracle",
                                                        "plan_oracle_frame");
  EXPECT_EQ(config["parameters"]["neighbor_frame"].get<std::string>(), "oracle");
  config = expect_same_path_on_one_and_two_threads(
      " --seed 3 --neighbor-frame oracle --lazy-edges true", "plan_oracle_frame_lazy");
  EXPECT_TRUE(config["parameters"]["lazy_edges"].get<bool>());
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  const auto dir = test::scratch_dir("plan_bad_frame");
  EXPECT_EQ(run("plan " + problem + " --neighbor-frame sideways --out " + dir.string() + kSetup),
            2);
}

TEST(PlanE2E, AutoNeighbourFrameIsTheCurrentOneBelowTheSwitchAndMovesAtARotationAbove) {
  // Below --neighbor-switch nodes "auto" is "current" exactly (same path byte for byte); with a
  // switch the tree passes, the index moves to the oracle frame at the next rotation once.
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  const auto cur = test::scratch_dir("plan_frame_current");
  const auto def = test::scratch_dir("plan_frame_auto");
  ASSERT_EQ(run("plan " + problem +
                " --seed 3 --rotation-interval 10 --neighbor-frame current --threads 1 --out " +
                cur.string() + kSetup),
            0);
  ASSERT_EQ(run("plan " + problem + " --seed 3 --rotation-interval 10 --threads 1 --out " +
                def.string() + kSetup),
            0);
  EXPECT_EQ(slurp(cur / "ring_on_rod.path"), slurp(def / "ring_on_rod.path"));
  const auto def_config = nlohmann::json::parse(slurp(def / "config.json"));
  EXPECT_EQ(def_config["parameters"]["neighbor_frame"].get<std::string>(), "auto");
  const auto def_report = nlohmann::json::parse(slurp(def / "ring_on_rod.path.json"));
  EXPECT_EQ(def_report["counts"]["neighbor_switch_iteration"].get<int>(), 0);
  ASSERT_GT(def_report["counts"]["rotations"].get<int>(), 2);

  // A switch at 1000 nodes: this run grows about 3,700 with a rotation every 10 extensions.
  expect_same_path_on_one_and_two_threads(" --seed 3 --rotation-interval 10 --neighbor-switch 1000",
                                          "plan_frame_switch");
  const auto sw = std::filesystem::path(CMG_BINARY_DIR) / "test-scratch" / "plan_frame_switch_a";
  const auto report = nlohmann::json::parse(slurp(sw / "ring_on_rod.path.json"));
  EXPECT_TRUE(report["solved"].get<bool>());
  const int at = report["counts"]["neighbor_switch_iteration"].get<int>();
  EXPECT_GE(at, 10);  // at a rotation (every 10 extensions), never before the first
  EXPECT_LT(at, report["counts"]["iterations"].get<int>());
  const auto bad = test::scratch_dir("plan_frame_switch_bad");
  EXPECT_EQ(run("plan " + problem + " --neighbor-frame oracle --neighbor-switch 10 --out " +
                bad.string() + kSetup),
            2);
}

TEST(PlanE2E, LazyEdgesCutAFailedSubtreeAndTheWrittenPathStillRevalidates) {
  // Straight steps of 0.3 (rrt) check only their end nodes under --lazy-edges, so many tree
  // edges pass through the rod (measured for this seed and --workspace 1: 148 edges certified on
  // candidate paths, 120 failed, 610 nodes cut off); the path finally returned must avoid them.
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  const auto dir = test::scratch_dir("plan_lazy_cut");
  ASSERT_EQ(run("plan " + problem + " --planner rrt --eta 0.3 --lazy-edges true --seed 2" +
                " --lazy-repair-depth 0 --workspace 1 --threads 1 --out " + dir.string() + kSetup),
            0);
  const auto report = nlohmann::json::parse(slurp(dir / "ring_on_rod.path.json"));
  EXPECT_TRUE(report["solved"].get<bool>());
  EXPECT_GE(report["counts"]["lazy_failures"].get<int>(), 10);
  EXPECT_EQ(report["counts"]["lazy_repaired"].get<int>(), 0);
  EXPECT_GE(report["counts"]["dead_nodes"].get<int>(),
            report["counts"]["lazy_failures"].get<int>());
  EXPECT_TRUE(report["revalidation"]["valid"].get<bool>());
}

TEST(PlanE2E, LazyEdgeRepairsSpliceNodesDeterministicallyAndTheTreeStaysParentsFirst) {
  // Straight steps of 0.15 with repairs on (the default depth): this seed repairs one failed
  // edge (measured: 1 repair, 1 inserted node, nothing cut). The inserted node becomes the parent
  // of an older node, and the written tree is renumbered so that every parent still precedes
  // its children.
  const std::string options = " --planner rrt --eta 0.15 --lazy-edges true --seed 2 --tree";
  expect_same_path_on_one_and_two_threads(options, "plan_lazy_repair");
  const auto dir = std::filesystem::path(CMG_BINARY_DIR) / "test-scratch" / "plan_lazy_repair_a";
  const auto report = nlohmann::json::parse(slurp(dir / "ring_on_rod.path.json"));
  EXPECT_TRUE(report["solved"].get<bool>());
  EXPECT_GE(report["counts"]["lazy_repaired"].get<int>(), 1);
  EXPECT_GE(report["counts"]["repair_nodes"].get<int>(),
            report["counts"]["lazy_repaired"].get<int>());
  EXPECT_TRUE(report["revalidation"]["valid"].get<bool>());
  std::ifstream in(report["tree_file"].get<std::string>());
  std::string line;
  std::getline(in, line);  // header
  int index = 0, parent = 0;
  while (in >> parent) {
    EXPECT_LT(parent, index) << "node " << index;
    std::getline(in, line);
    ++index;
  }
  EXPECT_EQ(index, report["counts"]["nodes"].get<int>());
}

TEST(PlanE2E, TreeFileHoldsEveryNodeEvenWhenUnsolved) {
  // A budget too small to reach the goal: the tree is still written, rooted at the start.
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  const auto dir = test::scratch_dir("plan_tree");
  EXPECT_EQ(run("plan " + problem + " --tree --max-iterations 16 --out " + dir.string() + kSetup),
            1);
  const auto report = nlohmann::json::parse(slurp(dir / "ring_on_rod.path.json"));
  EXPECT_FALSE(report["solved"].get<bool>());
  ASSERT_TRUE(report.contains("tree_file"));
  std::ifstream in(report["tree_file"].get<std::string>());
  std::string line;
  std::vector<std::array<double, 8>> rows;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::array<double, 8> r{};
    for (auto& v : r) ASSERT_TRUE(static_cast<bool>(ls >> v)) << line;
    rows.push_back(r);
  }
  ASSERT_EQ(rows.size(), report["counts"]["nodes"].get<std::size_t>());
  const Problem prob = load_problem(problem);
  EXPECT_EQ(rows[0][0], -1);
  EXPECT_LT((Eigen::Vector3d(rows[0][1], rows[0][2], rows[0][3]) - prob.start.position).norm(),
            1e-6);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    EXPECT_GE(rows[i][0], 0);
    EXPECT_LT(rows[i][0], static_cast<double>(i));  // parents come first
    EXPECT_NEAR(Eigen::Vector4d(rows[i][4], rows[i][5], rows[i][6], rows[i][7]).norm(), 1.0, 1e-6);
  }
  // With the render library, its picture too (its drawing has its own test).
  if (report.contains("tree_picture")) {
    EXPECT_EQ(report["tree_picture"].get<std::string>(), (dir / "ring_on_rod.tree.png").string());
    EXPECT_GT(std::filesystem::file_size(dir / "ring_on_rod.tree.png"), 1000u);
  }
}

// --equality-rescue retries a failed tangent-cone step along the equality projection. On the
// twisted slots it fires, the tree is the same on 1 and 2 threads, and every node it holds is
// within the node margin by an oracle built here.
TEST(PlanE2E, EqualityRescueFiresAndKeepsEveryNodeWithinTheMargin) {
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/twisted_slots.json";
  const std::string options =
      " --equality-rescue true --tree --max-iterations 100 --exact-samples 0 --seed 1";
  const auto a = test::scratch_dir("plan_eqr_a"), b = test::scratch_dir("plan_eqr_b");
  EXPECT_EQ(run("plan " + problem + options + " --threads 1 --out " + a.string() + kSetup), 1);
  EXPECT_EQ(run("plan " + problem + options + " --threads 2 --out " + b.string() + kSetup), 1);
  EXPECT_EQ(slurp(a / "twisted_slots.tree"), slurp(b / "twisted_slots.tree"));
  const auto report = nlohmann::json::parse(slurp(a / "twisted_slots.path.json"));
  EXPECT_TRUE(report["parameters"]["extend"]["equality_rescue"].get<bool>());
  EXPECT_GT(report["counts"]["equality_rescues"].get<std::uint64_t>(), 0u);

  SetupConfig sc;
  sc.sdf.resolution = 128;
  PreparedProblem p = prepare_problem(load_problem(problem), sc);
  const auto& norm = p.normalized.normalization;
  const double margin = report["parameters"]["extend"]["node_margin"].get<double>();
  std::ifstream in(a / "twisted_slots.tree");
  std::string line;
  std::size_t nodes = 0;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double parent;
    Pose w;
    ASSERT_TRUE(static_cast<bool>(ls >> parent >> w.position.x() >> w.position.y() >>
                                  w.position.z() >> w.orientation.x() >> w.orientation.y() >>
                                  w.orientation.z() >> w.orientation.w()));
    w.orientation.normalize();  // 9 digits in the file
    const double f = p.oracle->combined_clearance(norm.to_normalized(w).isometry());
    EXPECT_GT(f, -margin * p.oracle->config().delta * 1.001) << "node " << nodes;
    ++nodes;
  }
  EXPECT_EQ(nodes, report["counts"]["nodes"].get<std::size_t>());
}

TEST(PlanE2E, StartInCollisionIsAnErrorWithThePenetration) {
  const auto dir = test::scratch_dir("plan_collision");
  std::ofstream(dir / "scene.json") << R"({"name": "collide", "puzzle": {"type": "peg_in_hole"},
      "moving": {"start": {"position": [0.3, 0, 0.5], "quaternion_wxyz": [1, 0, 0, 0]}}})";
  const std::string cmd = std::string(CMG_EXE) + " plan " + (dir / "scene.json").string() +
                          " --out " + (dir / "out").string() + kSetup + " 2>" +
                          (dir / "err").string() + " >/dev/null";
  const int status = std::system(cmd.c_str());
  EXPECT_EQ(WEXITSTATUS(status), 2);
  const std::string err = slurp(dir / "err");
  EXPECT_NE(err.find("start is in collision: penetration"), std::string::npos) << err;
  // The report is still written and says why, in the file's units too (the report's own
  // start_clearance is the same penetration).
  const auto report = nlohmann::json::parse(slurp(dir / "out" / "collide.path.json"));
  char units[64];
  std::snprintf(units, sizeof units, "in input units: penetration %.6g",
                -report["start_clearance"].get<double>());
  EXPECT_NE(err.find(units), std::string::npos) << err;
  EXPECT_FALSE(report["solved"].get<bool>());
  EXPECT_EQ(report["status"], "invalid start");
  EXPECT_TRUE(report["path_file"].is_null());
}

// Ctrl-C during the search: exit 130, the report says "interrupted" with the statistics so far,
// and the output folder holds only complete files (no path, no temporary files).
TEST(PlanE2E, InterruptStillWritesTheReport) {
  const auto dir = test::scratch_dir("plan_interrupt");
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/twisted_slots.json";
  test::CmgProcess plan(dir / "log",
                        {"plan", problem, "--sdf-resolution", "128", "--no-cache", "--threads", "1",
                         "--time-limit", "300", "--out", dir.string()});
  // The first progress line means the search is running.
  ASSERT_TRUE(plan.wait_for(" iter ")) << plan.log();
  EXPECT_EQ(plan.interrupt(), 130) << plan.log();
  const auto report = nlohmann::json::parse(slurp(dir / "twisted_slots.path.json"));
  EXPECT_FALSE(report["solved"].get<bool>());
  EXPECT_EQ(report["status"], "interrupted");
  EXPECT_TRUE(report["interrupted"].get<bool>());
  EXPECT_TRUE(report["path_file"].is_null());
  EXPECT_GT(report["counts"]["iterations"].get<std::uint64_t>(), 0u);
  EXPECT_GT(report["counts"]["nodes"].get<std::uint64_t>(), 1u);
  for (const auto& e : std::filesystem::directory_iterator(dir)) {
    const std::string name = e.path().filename().string();
    EXPECT_TRUE(name == "log" || name == "config.json" || name == "twisted_slots.path.json")
        << name;
  }
}

// Plans ring_on_rod with `option value`, sends Ctrl-C `delay_ms` after the post-processing starts,
// and checks what a stop there must give: exit 130, a report that is not "solved" and whose
// message contains `why`, the path so far written whole (valid on the grid, not checked), and no
// temporary file left. Not a timed test (the machine may be loaded): the stop shows in the report.
void expect_stop_in_postprocessing(const std::string& name, const std::string& option,
                                   const std::string& value, int delay_ms, const std::string& why) {
  const auto dir = test::scratch_dir("plan_interrupt_" + name);
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  test::CmgProcess plan(dir / "log", {"plan", problem, "--sdf-resolution", "128", "--no-cache",
                                      "--threads", "1", option, value, "--out", dir.string()});
  ASSERT_TRUE(plan.wait_for("post-processing")) << plan.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(delay_ms));
  EXPECT_EQ(plan.interrupt(), 130) << plan.log();
  EXPECT_NE(plan.log().find("INTERRUPTED"), std::string::npos) << plan.log();
  const auto report = nlohmann::json::parse(slurp(dir / "ring_on_rod.path.json"));
  EXPECT_FALSE(report["solved"].get<bool>());
  EXPECT_EQ(report["status"], "interrupted");
  EXPECT_TRUE(report["interrupted"].get<bool>());
  EXPECT_NE(report["message"].get<std::string>().find(why), std::string::npos) << report["message"];
  EXPECT_TRUE(report["max_penetration"].is_null());
  EXPECT_TRUE(report["exact_check"].is_null());
  ASSERT_TRUE(report["path_file"].is_string());
  const Path path = read_path(report["path_file"].get<std::string>());
  EXPECT_EQ(path.poses.size(), report["path"]["poses"].get<std::size_t>());
  for (const auto& e : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
}

// Ctrl-C during the exact repair (2M exact samples make it ~15 s here, against 1.4 s at the
// default): the run stops within a pose. On a quiet machine it ends 0.30 s after the signal,
// against ~13 s for the rest of the stage.
TEST(PlanE2E, InterruptDuringPostProcessingWritesTheUncheckedPath) {
  expect_stop_in_postprocessing("post", "--exact-samples", "2000000", 1000,
                                "interrupted during post-processing");
}

// Ctrl-C while shortcutting (10^8 attempts: minutes, which an unpolled loop would run to the
// end): the attempts stop, and the shortcut path (each shortcut is certified) is written unchecked.
TEST(PlanE2E, InterruptDuringShortcuttingStopsIt) {
  expect_stop_in_postprocessing("shortcut", "--shortcut-attempts", "100000000", 500,
                                "not re-validated");
}

// Ctrl-C during the `--exact-retries` searches: 50 samples per part make every ring_on_rod path
// about 1.8 delta deep by the exact check, so the run keeps searching (0.3 s per attempt) until
// the signal. It keeps the earlier path, valid on the grid and written whole, says that Ctrl-C
// stopped the retries, and exits 130 like every interrupted run, so a script can tell it from a
// finished one. The path is beyond delta by the exact check, so it is not solved.
TEST(PlanE2E, InterruptDuringTheRetriesKeepsTheEarlierPathAndExits130) {
  const auto dir = test::scratch_dir("plan_interrupt_retries");
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  test::CmgProcess plan(dir / "log", {"plan",
                                      problem,
                                      "--feature-samples",
                                      "false",
                                      "--sdf-resolution",
                                      "64",
                                      "--no-cache",
                                      "--exact-repair",
                                      "0",
                                      "--samples",
                                      "50",
                                      "--seed",
                                      "3",
                                      "--threads",
                                      "2",
                                      "--workspace",
                                      "1",
                                      "--time-limit",
                                      "300",
                                      "--exact-retries",
                                      "100000",
                                      "--out",
                                      dir.string()});
  ASSERT_TRUE(plan.wait_for("(retry 3 of")) << plan.log();
  EXPECT_EQ(plan.interrupt(), 130) << plan.log();
  EXPECT_NE(plan.log().find("INTERRUPTED, not solved (beyond delta)"), std::string::npos)
      << plan.log();
  const auto report = nlohmann::json::parse(slurp(dir / "ring_on_rod.path.json"));
  EXPECT_FALSE(report["solved"].get<bool>());
  EXPECT_TRUE(report["interrupted"].get<bool>());
  EXPECT_EQ(report["status"], "exact solution");
  const std::string message = report["message"].get<std::string>();
  EXPECT_NE(message.find("beyond delta by the exact check"), std::string::npos) << message;
  EXPECT_NE(message.find("Ctrl-C stopped the exact-check retries"), std::string::npos) << message;
  EXPECT_GE(report["attempts"].size(), 4u);
  EXPECT_FALSE(report["exact_check"]["within_delta"].get<bool>());
  ASSERT_TRUE(report["path_file"].is_string());
  const Path path = read_path(report["path_file"].get<std::string>());
  EXPECT_EQ(path.poses.size(), report["path"]["poses"].get<std::size_t>());
  EXPECT_TRUE(report["revalidation"]["valid"].get<bool>());
}

// A coarse sample set (500 per part, no crease samples) lets the planner's grid check miss points
// between samples, so its first ring_on_rod path is beyond delta by the exact check (1.07 delta,
// repair off). `--exact-retries` then searches again with derived seeds: the report lists every
// attempt, keeps the first path within delta or else the shallowest, and counts the replaced
// attempts' post-processing as planning time. A kept path beyond delta is written but is not
// solved, and the run exits 1.
TEST(PlanE2E, ExactCheckBeyondDeltaSearchesAgain) {
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/ring_on_rod.json";
  const std::string coarse =
      " --feature-samples false --sdf-resolution 64 --no-cache --quiet "
      "--exact-repair 0 --time-limit 60 --threads 2 --workspace 1";  // seeds measured at 1
  auto plan = [&](const std::string& name, const std::string& extra, int exit_code) {
    const auto dir = test::scratch_dir("plan_retry_" + name);
    EXPECT_EQ(run("plan " + problem + coarse + extra + " --out " + dir.string()), exit_code)
        << name;
    auto report = nlohmann::json::parse(slurp(sidecar_file(dir / "ring_on_rod.path")));
    EXPECT_TRUE(std::filesystem::exists(report["path_file"].get<std::string>())) << name;
    EXPECT_TRUE(report["revalidation"]["valid"].get<bool>()) << name;
    EXPECT_EQ(report["solved"].get<bool>(), report["exact_check"]["within_delta"].get<bool>());
    return report;
  };
  auto sum = [](const nlohmann::json& attempts, std::size_t kept) {
    double t = 0;
    for (std::size_t i = 0; i < attempts.size(); ++i)
      t += attempts[i]["search_s"].get<double>() +
           (i == kept ? 0.0 : attempts[i]["postprocess_s"].get<double>());
    return t;
  };
  // No retries: the one path, beyond delta.
  const auto once = plan("off", " --exact-retries 0 --samples 500 --seed 1", 1);
  ASSERT_EQ(once["attempts"].size(), 1u);
  EXPECT_FALSE(once["exact_check"]["within_delta"].get<bool>());
  EXPECT_FALSE(once["solved"].get<bool>());  // a valid path on the grid only
  EXPECT_TRUE(once["attempts"][0]["revalidated"].get<bool>());
  EXPECT_FALSE(once["attempts"][0]["solved"].get<bool>());
  EXPECT_NE(once["message"].get<std::string>().find("not solved: the path is valid on the "
                                                    "planner's grid but beyond delta"),
            std::string::npos)
      << once["message"];
  // The margin: the same first path, checked against 0.001 x delta, is beyond it; at 1 x delta
  // (the default) the verdict is the plain comparison with delta (beyond, as above).
  const auto strict =
      plan("strict", " --exact-retries 0 --samples 500 --seed 1 --exact-accept 0.001", 1);
  EXPECT_EQ(strict["exact_check"]["max_penetration_normalized"],
            once["exact_check"]["max_penetration_normalized"]);
  EXPECT_EQ(strict["exact_check"]["accept"].get<double>(), 0.001);
  EXPECT_EQ(once["exact_check"]["accept"].get<double>(), 1.0);  // the default
  const auto plain = plan("plain", " --exact-retries 0 --samples 500 --seed 1 --exact-accept 1", 1);
  EXPECT_FALSE(plain["exact_check"]["within_delta"].get<bool>());
  EXPECT_GT(plain["exact_check"]["max_penetration_normalized"].get<double>(),
            plain["setup"]["oracle"]["delta"].get<double>());
  // Two allowed: the first retry is within delta and is kept.
  const auto again = plan("on", " --exact-retries 2 --samples 500 --seed 1", 0);
  const auto& a = again["attempts"];
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(a[0]["seed"].get<std::uint64_t>(), 1u);
  EXPECT_FALSE(a[0]["exact_within_delta"].get<bool>());
  EXPECT_EQ(a[0]["exact_max_penetration_normalized"],
            once["exact_check"]["max_penetration_normalized"]);  // the same first search
  EXPECT_NE(a[1]["seed"].get<std::uint64_t>(), 1u);
  EXPECT_TRUE(a[1]["exact_within_delta"].get<bool>());
  EXPECT_FALSE(a[0]["solved"].get<bool>());
  EXPECT_TRUE(a[1]["solved"].get<bool>());
  EXPECT_TRUE(again["solved"].get<bool>());
  EXPECT_TRUE(again["exact_check"]["within_delta"].get<bool>());
  EXPECT_EQ(again["exact_check"]["max_penetration_normalized"],
            a[1]["exact_max_penetration_normalized"]);
  EXPECT_EQ(again["seed"].get<std::uint64_t>(), 1u);  // the user's seed
  EXPECT_NEAR(again["planning_time_s"].get<double>(), sum(a, 1), 1e-6);
  // A sparser sample set: every attempt beyond delta, the shallowest kept (here the middle one, so
  // a shallower retry replaces the first path and a deeper one does not replace it).
  const auto sparse = plan("sparse", " --exact-retries 2 --samples 200 --seed 7", 1);
  const auto& b = sparse["attempts"];
  ASSERT_EQ(b.size(), 3u);
  std::size_t shallowest = 0;
  for (std::size_t i = 0; i < b.size(); ++i) {
    EXPECT_FALSE(b[i]["exact_within_delta"].get<bool>()) << i;
    if (b[i]["exact_max_penetration_normalized"].get<double>() <
        b[shallowest]["exact_max_penetration_normalized"].get<double>())
      shallowest = i;
  }
  EXPECT_EQ(shallowest, 1u);
  EXPECT_EQ(sparse["exact_check"]["max_penetration_normalized"],
            b[shallowest]["exact_max_penetration_normalized"]);
  EXPECT_NEAR(sparse["planning_time_s"].get<double>(), sum(b, shallowest), 1e-6);
}

// Out of memory inside the search's OpenMP region: a clear message and exit 1, where
// std::terminate used to abort (SIGABRT, core dump). 10M samples under a 3 GB address-space cap.
TEST(PlanE2E, OutOfMemoryIsReportedNotAborted) {
  CMG_SKIP_IN_SHADOW_SANITIZER_BUILD();
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json";
  const auto dir = test::scratch_dir("plan_oom");
  const std::string cmd =
      "ulimit -v 3000000; " + std::string(CMG_EXE) + " plan " + problem +
      " --samples 10000000 --sdf-resolution 64 --no-cache --quiet --time-limit 60 --out " +
      dir.string() + " > " + (dir / "out").string() + " 2> " + (dir / "err").string();
  const int status = std::system(("bash -c '" + cmd + "'").c_str());
  ASSERT_TRUE(WIFEXITED(status)) << status;
  EXPECT_EQ(WEXITSTATUS(status), 1);
  EXPECT_NE(slurp(dir / "err").find("error: out of memory"), std::string::npos)
      << slurp(dir / "err");
}

TEST(PlanE2E, BadParametersAreRejected) {
  const std::string problem = std::string(CMG_SOURCE_DIR) + "/scenes/peg_in_hole.json";
  EXPECT_EQ(run("plan " + problem + " --planner nope"), 2);
  EXPECT_EQ(run("plan " + problem + " --time-limit -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --eta 0"), 2);
  EXPECT_EQ(run("plan " + problem + " --eta 1e20"), 2);   // crashed (SIGSEGV)
  EXPECT_EQ(run("plan " + problem + " --eta 1e-20"), 2);  // ran out its time, unsolved
  EXPECT_EQ(run("plan " + problem + " --seed -1"), 2);    // not 2^64 - 1
  EXPECT_EQ(run("plan " + problem + " --seed 18446744073709551616"), 2);  // was saturated
  EXPECT_EQ(run("plan " + problem + " --time-limit 1e300"), 2);
  EXPECT_EQ(run("plan " + problem + " --planner RRTConnect --time-limit 1e300"), 2);  // ran 0 s
  EXPECT_EQ(run("plan " + problem + " --sample-seed -2"), 2);
  EXPECT_EQ(run("plan " + problem + " --max-iterations -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --retraction adamw"), 2);
  EXPECT_EQ(run("plan " + problem + " --clustering k-means"), 2);
  EXPECT_EQ(run("plan " + problem + " --step-halvings 11"), 2);
  EXPECT_EQ(run("plan " + problem + " --section-search -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --exact-repair 1.5"), 2);
  // A resolution whose step count overflowed re-validated each edge at its ends only.
  EXPECT_EQ(run("plan " + problem + " --validation-resolution 1e-12"), 2);
  EXPECT_EQ(run("plan " + problem + " --output-resolution 1e-7"), 2);
  EXPECT_EQ(run("plan " + problem + " --validation-resolution inf"), 2);  // checked the ends only
  EXPECT_EQ(run("plan " + problem + " --sdf-padding 1e308"), 2);          // crashed
  EXPECT_EQ(run("plan " + problem + " --sdf-band 100000"), 2);
  EXPECT_EQ(run("plan " + problem + " --threads 1000000000"), 2);  // libgomp ran out of memory
  EXPECT_EQ(run("plan " + problem + " --refine-scale 0"), 2);
  EXPECT_EQ(run("plan " + problem + " --node-margin 1"), 2);
  EXPECT_EQ(run("plan " + problem + " --retract-target -0.99"), 2);  // below -node_margin
  EXPECT_EQ(run("plan " + problem + " --exact-samples -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --exact-samples 20000000"), 2);
  EXPECT_EQ(run("plan " + problem + " --exact-below 1"), 2);
  EXPECT_EQ(run("plan " + problem + " --local-fraction 1.5"), 2);
  EXPECT_EQ(run("plan " + problem + " --local-cell 0"), 2);
  EXPECT_EQ(run("plan " + problem + " --local-radius -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --manifold-steps -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --manifold-steps 101"), 2);
  EXPECT_EQ(run("plan " + problem + " --lazy-edges true --local-fraction 0.5"), 2);
  EXPECT_EQ(run("plan " + problem + " --lazy-edges maybe"), 2);
  EXPECT_EQ(run("plan " + problem + " --lazy-edges -1"), 2);  // CLI11 alone reads it as false
  EXPECT_EQ(run("plan " + problem + " --reverse-contacts 2"), 2);
  EXPECT_EQ(run("plan " + problem + " --feature-samples -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --lazy-repair-depth -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --lazy-repair-depth 9"), 2);
  EXPECT_EQ(run("plan " + problem + " --exact-retries -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --exact-accept 0"), 2);
  EXPECT_EQ(run("plan " + problem + " --exact-accept 1.01"), 2);
  EXPECT_EQ(run("plan " + problem + " --exact-accept nan"), 2);
  EXPECT_EQ(run("plan " + problem + " --workspace 0"), 2);
  EXPECT_EQ(run("plan " + problem + " --workspace 2x"), 2);
  EXPECT_EQ(run("plan " + problem + " --workspace nan"), 2);
  EXPECT_EQ(run("plan " + problem + " --workspace 1e39"), 2);  // crashed (float overflow)
  EXPECT_EQ(run("plan " + problem + " --workspace 20000"), 2);
  EXPECT_EQ(run("plan " + problem + " --workspace automatic"), 2);
  EXPECT_EQ(run("plan " + problem + " --rotation-interval -1"), 2);
  EXPECT_EQ(run("plan " + problem + " --shortcut-attempts -1"), 2);
  // Options the chosen planner does not read are refused, not silently ignored.
  const std::string quick = " --time-limit 5 --no-cache --sdf-resolution 64";
  EXPECT_EQ(run("plan " + problem + " --planner trrrt --uniform-fraction 0.3" + quick), 2);
  EXPECT_EQ(run("plan " + problem + " --planner rrt --node-margin 0.9" + quick), 2);
  EXPECT_EQ(run("plan " + problem + " --planner RRTConnect --eta 0.02" + quick), 2);
  // The equality rescue retries tangent-cone steps: inert, hence refused, without them.
  EXPECT_EQ(run("plan " + problem + " --planner rrt --equality-rescue true"), 2);
  EXPECT_EQ(run("plan " + problem + " --no-tangent-cone --equality-rescue true"), 2);
}

}  // namespace
}  // namespace cmg
