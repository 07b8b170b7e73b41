// End-to-end: `cmg render` on a path file with its sidecar, and its error exits.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>

#include "models/atomic_file.h"
#include "render/image.h"
#include "tests/test_helpers.h"
#include "tests/test_render_fixture.h"

namespace cmg {
namespace {

// Runs `env CMG_EXE args` through the shell; returns the exit code and stdout+stderr.
std::pair<int, std::string> cmg_render(const std::string& args, const std::string& env = "") {
  const std::string cmd = env + " " + CMG_EXE + " render " + args + " 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  if (!pipe) return {-1, "popen failed"};
  std::string output;
  char buf[4096];
  while (std::size_t n = std::fread(buf, 1, sizeof buf, pipe)) output.append(buf, n);
  const int status = ::pclose(pipe);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, output};
}

const std::string kSmall = " --sdf-resolution 64 --samples 2000 --no-cache";

TEST(RenderCli, StripAndSequenceFromAPathFile) {
  const auto dir = test::scratch_dir("render_cli");
  const auto path = test::write_render_path(dir).string();
  const auto [code, out] = cmg_render(path + " --strip " + (dir / "strip.png").string() +
                                      " --panels 3 --size 240x160 --azimuth 100" + kSmall);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("3 panels"), std::string::npos) << out;
  const RgbImage strip = read_png(dir / "strip.png");
  EXPECT_EQ(strip.width, 720);
  EXPECT_EQ(strip.height, 160);

  const auto [scode, sout] =
      cmg_render(path + " --sequence " + (dir / "frames").string() +
                 " --every 10 --step 0.05 --size 120x90 --no-shadows" + " --msaa 0" + kSmall);
  ASSERT_EQ(scode, 0) << sout;
  int frames = 0;
  for (const auto& e : std::filesystem::directory_iterator(dir / "frames")) {
    ++frames;
    EXPECT_EQ(read_png(e.path()).width, 120);
  }
  EXPECT_GT(frames, 3);
  EXPECT_NE(sout.find(std::to_string(frames) + " frames"), std::string::npos) << sout;
  // Each run writes its resolved configuration and counts beside its output.
  const auto strip_record = nlohmann::json::parse(read_file(dir / "strip.png.json"));
  EXPECT_EQ(strip_record["view"]["width"], 240);
  EXPECT_EQ(strip_record["view"]["azimuth"], 100.0);
  EXPECT_EQ(strip_record["strip"]["panels"], 3);
  const auto frames_record = nlohmann::json::parse(read_file(dir / "frames.json"));
  EXPECT_EQ(frames_record["sequence"]["frames"], frames);
  EXPECT_EQ(frames_record["sequence"]["every"], 10);
  EXPECT_FALSE(frames_record["sequence"]["interrupted"].get<bool>());
  EXPECT_FALSE(frames_record["view"]["shadows"].get<bool>());

  // Without ffmpeg the frames are still written and the message says what is missing.
  const auto [vcode, vout] =
      cmg_render(path + " --sequence " + (dir / "frames2").string() + " --video " +
                     (dir / "m.mp4").string() + " --every 20 --size 64x48" + kSmall,
                 "PATH=/nonexistent");
  EXPECT_EQ(vcode, 1) << vout;
  EXPECT_NE(vout.find("ffmpeg is not installed"), std::string::npos) << vout;
  EXPECT_FALSE(std::filesystem::exists(dir / "m.mp4"));
  EXPECT_TRUE(std::filesystem::exists(dir / "frames2" / "frame_00000.png"));
}

// --camera fixed renders today's single camera; the default frames each panel on the parts and
// says how much of the panel they fill.
TEST(RenderCli, CameraFollowsThePartsUnlessFixed) {
  const auto dir = test::scratch_dir("render_cli_camera");
  const auto path = test::write_render_path(dir).string();
  const std::string common = " --panels 3 --size 240x160 --no-shadows --msaa 0" + kSmall;
  const auto [code, out] = cmg_render(path + " --strip " + (dir / "follow.png").string() + common);
  ASSERT_EQ(code, 0) << out;
  EXPECT_NE(out.find("fill 0.8"), std::string::npos) << out;  // 1/1.08 less the labels
  const auto [fcode, fout] = cmg_render(path + " --strip " + (dir / "fixed.png").string() +
                                        " --camera fixed --framing path" + common);
  ASSERT_EQ(fcode, 0) << fout;
  EXPECT_NE(read_png(dir / "follow.png").pixels, read_png(dir / "fixed.png").pixels);
  const auto follow = nlohmann::json::parse(read_file(dir / "follow.png.json"));
  const auto fixed = nlohmann::json::parse(read_file(dir / "fixed.png.json"));
  EXPECT_EQ(follow["view"]["camera"], "follow");
  EXPECT_EQ(fixed["view"]["camera"], "fixed");
  EXPECT_EQ(fixed["view"]["framing"], "path");
  ASSERT_EQ(follow["strip"]["fill"].size(), 3u);
  for (int k = 0; k < 3; ++k)
    EXPECT_GT(follow["strip"]["fill"][k]["span"].get<double>(),
              fixed["strip"]["fill"][k]["span"].get<double>())
        << k;

  const auto [scode, sout] =
      cmg_render(path + " --sequence " + (dir / "frames").string() +
                 " --step 0.05 --follow-window 0.5 --size 120x90 --no-shadows --msaa 0" + kSmall);
  ASSERT_EQ(scode, 0) << sout;
  EXPECT_NE(sout.find("fill      least"), std::string::npos) << sout;
  const auto frames = nlohmann::json::parse(read_file(dir / "frames.json"));
  EXPECT_EQ(frames["sequence"]["follow_seconds"], 0.5);
  EXPECT_GT(frames["sequence"]["fill"]["least_span"].get<double>(), 0.5);
}

TEST(RenderCli, HelpShowsDefaults) {
  const auto [code, out] = cmg_render("--help");
  EXPECT_EQ(code, 0);
  for (const char* s : {"--strip", "--panels", "--size", "640x480", "--every", "--video",
                        "--azimuth", "--camera", "follow", "--follow-window"})
    EXPECT_NE(out.find(s), std::string::npos) << s;
}

TEST(RenderCli, BadInputsExitWithCodeTwo) {
  const auto dir = test::scratch_dir("render_cli_bad");
  const auto path = test::write_render_path(dir).string();
  const std::string strip = " --strip " + (dir / "s.png").string();
  auto expect_error = [&](const std::string& args, const std::string& message) {
    const auto [code, out] = cmg_render(args);
    EXPECT_EQ(code, 2) << args << "\n" << out;
    EXPECT_NE(out.find(message), std::string::npos) << args << "\n" << out;
  };
  expect_error(path + kSmall, "nothing to write");
  expect_error(path + strip + " --size 640by480" + kSmall, "WIDTHxHEIGHT");
  expect_error(path + strip + " --panels 0" + kSmall, "panels");
  expect_error(path + strip + " --elevation 95" + kSmall, "elevation");
  // ffmpeg could not parse 1e-20, after every frame was rendered (exit 1).
  expect_error(path + " --video " + (dir / "v.mp4").string() + " --fps 1e-20" + kSmall, "--fps");
  expect_error((dir / "missing.path").string() + strip, "missing.path");
  // Options of an output not asked for (they were ignored).
  expect_error(path + strip + " --fps 10" + kSmall, "--fps sets the video");
  expect_error(path + strip + " --step 0.1" + kSmall, "--step sets the image sequence");
  expect_error(path + " --sequence " + (dir / "q").string() + " --panels 3" + kSmall,
               "--panels sets the strip");
  expect_error(path + strip + " --camera moving" + kSmall, "--camera must be");
  expect_error(path + strip + " --framing assembly" + kSmall, "add --camera fixed");
  expect_error(path + strip + " --follow-window 2" + kSmall, "--follow-window sets the image");
  expect_error(
      path + " --sequence " + (dir / "q").string() + " --camera fixed --follow-window 2" + kSmall,
      "--follow-window sets the following camera");
  expect_error(path + " --sequence " + (dir / "q").string() + " --follow-window -1" + kSmall,
               "--follow-window must be");

  write_file_atomic(dir / "bad.path", "0 0 0.81 0 0 0\n");
  expect_error((dir / "bad.path").string() + strip + kSmall, "bad.path");
  write_file_atomic(dir / "lonely.path", "0 0 0.81 0 0 0 1\n");
  expect_error((dir / "lonely.path").string() + strip + kSmall, "sidecar");
  write_file_atomic(dir / "lonely.path.json", R"({"problem_file": "nowhere.json"})");
  expect_error((dir / "lonely.path").string() + strip + kSmall, "nowhere.json");
  EXPECT_FALSE(std::filesystem::exists(dir / "s.png"));
}

}  // namespace
}  // namespace cmg
