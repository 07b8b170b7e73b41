// SDF grid files: the binary cache (round trip, corruption, keys) and the build's input checks.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "models/error.h"
#include "planner/geometry/sdf_grid.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

using test::scratch_dir;

SdfGridConfig config(int resolution) {
  SdfGridConfig c;
  c.resolution = resolution;
  return c;
}

void flip_byte(const std::filesystem::path& file, std::uintmax_t at) {
  std::fstream f(file, std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(static_cast<std::streamoff>(at));
  char ch;
  f.read(&ch, 1);
  ch = static_cast<char>(ch ^ 0x10);
  f.seekp(static_cast<std::streamoff>(at));
  f.write(&ch, 1);
}

void expect_corrupt(const std::filesystem::path& file) {
  try {
    SdfGrid::load(file);
    ADD_FAILURE() << "load accepted a corrupt file";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("corrupt"), std::string::npos) << e.what();
  }
}

bool identical(const SdfGrid& a, const SdfGrid& b) {
  return a.dims() == b.dims() && a.origin() == b.origin() && a.spacing() == b.spacing() &&
         a.band() == b.band() && a.lipschitz() == b.lipschitz() &&
         a.data().size() == b.data().size() &&
         std::memcmp(a.data().data(), b.data().data(), a.data().size() * sizeof(float)) == 0;
}

TEST(SdfCache, SaveLoadRoundTripAndCorruption) {
  const auto dir = scratch_dir("io");
  const SdfGrid g = SdfGrid::build(test::torus_mesh(0.6, 0.25, 24, 12), config(32));
  const auto file = dir / "g.bin";
  g.save(file);
  const SdfGrid r = SdfGrid::load(file);
  EXPECT_TRUE(identical(g, r));
  const Eigen::Vector3f p(0.31f, -0.2f, 0.05f);
  EXPECT_EQ(g.value(p), r.value(p));
  const auto size = std::filesystem::file_size(file);
  for (const std::uintmax_t at : {std::uintmax_t{3}, std::uintmax_t{45}, size / 2, size - 1}) {
    const auto bad = dir / ("flip" + std::to_string(at) + ".bin");
    std::filesystem::copy_file(file, bad);
    flip_byte(bad, at);
    expect_corrupt(bad);
  }
  const auto cut = dir / "cut.bin";
  std::filesystem::copy_file(file, cut);
  std::filesystem::resize_file(cut, size - 4);
  expect_corrupt(cut);
  std::filesystem::resize_file(cut, 20);
  expect_corrupt(cut);
  EXPECT_THROW(SdfGrid::load(dir / "missing.bin"), InputError);
  std::filesystem::remove_all(dir);
}

TEST(SdfCache, BuildCachedHitsAndRebuildsAfterCorruption) {
  const auto dir = scratch_dir("cache") / "nested";
  const Mesh m = test::sphere_mesh({0.2, -0.1, 0.3}, 0.7);
  SdfBuildStats s1, s2, s3, s4;
  const SdfGrid a = SdfGrid::build_cached(m, config(32), dir, &s1);
  EXPECT_FALSE(s1.cache_hit);
  ASSERT_TRUE(std::filesystem::exists(s1.cache_file));
  EXPECT_NE(s1.cache_file.find("-r32.bin"), std::string::npos);
  const SdfGrid b = SdfGrid::build_cached(m, config(32), dir, &s2);
  EXPECT_TRUE(s2.cache_hit);
  EXPECT_EQ(s2.cache_file, s1.cache_file);
  EXPECT_TRUE(identical(a, b));
  flip_byte(s1.cache_file, std::filesystem::file_size(s1.cache_file) / 2);
  const SdfGrid c = SdfGrid::build_cached(m, config(32), dir, &s3);
  EXPECT_FALSE(s3.cache_hit);
  EXPECT_TRUE(identical(a, c));
  EXPECT_TRUE(identical(a, SdfGrid::load(s3.cache_file)));  // rewritten, valid again
  // Another mesh or config is another entry; the thread count is not part of the key.
  SdfGridConfig other = config(32);
  other.band_voxels = 2;
  SdfGrid::build_cached(m, other, dir, &s4);
  EXPECT_FALSE(s4.cache_hit);
  EXPECT_NE(s4.cache_file, s1.cache_file);
  other = config(32);
  other.threads = 1;
  SdfGrid::build_cached(m, other, dir, &s4);
  EXPECT_TRUE(s4.cache_hit);
  std::filesystem::remove_all(dir.parent_path());
}

TEST(SdfConfig, InvalidInputThrows) {
  const Mesh m = test::box_mesh({0, 0, 0}, {1, 1, 1});
  auto message = [&](const Mesh& mesh, const SdfGridConfig& c) -> std::string {
    try {
      SdfGrid::build(mesh, c);
    } catch (const InputError& e) {
      return e.what();
    }
    return "no exception";
  };
  SdfGridConfig c = config(7);
  EXPECT_NE(message(m, c).find("7"), std::string::npos);
  c.resolution = 1025;
  EXPECT_NE(message(m, c).find("1025"), std::string::npos);
  c = config(16);
  c.padding = -0.5;
  EXPECT_NE(message(m, c).find("-0.5"), std::string::npos);
  c.padding = NAN;
  EXPECT_NE(message(m, c).find("padding"), std::string::npos);
  c = config(16);
  c.band_voxels = 0;
  EXPECT_NE(message(m, c).find("band_voxels"), std::string::npos);
  EXPECT_NE(message(Mesh{}, config(16)).find("no triangles"), std::string::npos);
  Mesh broken = m;
  broken.triangles[3][1] = 99;
  EXPECT_NE(message(broken, config(16)).find("99"), std::string::npos);
  const auto dir = scratch_dir("bad");
  EXPECT_THROW(SdfGrid::build_cached(m, config(7), dir, nullptr), InputError);
  std::filesystem::remove_all(dir);
  EXPECT_NO_THROW(SdfGrid::build(m, config(8)));
}

}  // namespace
}  // namespace cmg
