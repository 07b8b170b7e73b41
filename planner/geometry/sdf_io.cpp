// SdfGrid binary file format and the content-keyed build cache (format: docs/sdf.md).
#include <unistd.h>

#include <bit>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <system_error>

#include "models/error.h"
#include "planner/geometry/sdf_grid.h"
#include "planner/geometry/sdf_internal.h"

namespace cmg {
namespace {

static_assert(std::endian::native == std::endian::little, "file format is little-endian");

constexpr char kMagic[8] = {'C', 'M', 'G', 'S', 'D', 'F', '0', '1'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 80;
constexpr std::uint64_t kFnvOffset = 1469598103934665603ull;
constexpr std::uint64_t kFnvPrime = 1099511628211ull;

std::uint64_t fnv1a(const void* bytes, std::size_t n, std::uint64_t h = kFnvOffset) {
  const auto* p = static_cast<const unsigned char*>(bytes);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * kFnvPrime;
  return h;
}

// FNV-style hash on 64-bit words in four independent lanes (the byte-wise loop is ~8x slower on
// a 55 MB grid). Any single flipped or changed byte changes the result.
std::uint64_t fast_hash(const void* bytes, std::size_t n, std::uint64_t seed) {
  const auto* p = static_cast<const unsigned char*>(bytes);
  std::uint64_t lane[4] = {seed, seed ^ 0x9e3779b97f4a7c15ull, seed + 1,
                           seed ^ 0xff51afd7ed558ccdull};
  std::size_t i = 0;
  for (; i + 32 <= n; i += 32)
    for (int l = 0; l < 4; ++l) {
      std::uint64_t w;
      std::memcpy(&w, p + i + 8 * l, 8);
      lane[l] = (lane[l] ^ w) * kFnvPrime;
    }
  std::uint64_t h = fnv1a(p + i, n - i, seed);
  for (int l = 0; l < 4; ++l) h = fnv1a(&lane[l], 8, h);
  return h;
}

struct Header {
  std::int32_t dims[3];
  float origin[3];
  double spacing, band, lipschitz;
  std::uint64_t key, count;
};

template <typename T>
void put(unsigned char* buf, std::size_t& at, const T& v) {
  std::memcpy(buf + at, &v, sizeof v);
  at += sizeof v;
}
template <typename T>
void get(const unsigned char* buf, std::size_t& at, T& v) {
  std::memcpy(&v, buf + at, sizeof v);
  at += sizeof v;
}

void encode(const Header& h, unsigned char* buf) {
  std::size_t at = 0;
  std::memcpy(buf, kMagic, 8);
  at = 8;
  put(buf, at, kVersion);
  for (int a = 0; a < 3; ++a) put(buf, at, h.dims[a]);
  for (int a = 0; a < 3; ++a) put(buf, at, h.origin[a]);
  put(buf, at, std::uint32_t{0});  // reserved, aligns the doubles
  put(buf, at, h.spacing);
  put(buf, at, h.band);
  put(buf, at, h.lipschitz);
  put(buf, at, h.key);
  put(buf, at, h.count);
}

[[noreturn]] void corrupt(const std::filesystem::path& file, const std::string& why) {
  throw InputError("corrupt SDF grid file " + file.string() + ": " + why);
}

// Parses and checks the header against the file size; the data checksum is checked by load().
Header decode(const unsigned char* buf, std::uintmax_t file_size,
              const std::filesystem::path& file) {
  if (std::memcmp(buf, kMagic, 8) != 0) corrupt(file, "bad magic");
  std::size_t at = 8;
  std::uint32_t version, reserved;
  get(buf, at, version);
  if (version != kVersion) corrupt(file, "unsupported version " + std::to_string(version));
  Header h;
  for (int a = 0; a < 3; ++a) get(buf, at, h.dims[a]);
  for (int a = 0; a < 3; ++a) get(buf, at, h.origin[a]);
  get(buf, at, reserved);
  get(buf, at, h.spacing);
  get(buf, at, h.band);
  get(buf, at, h.lipschitz);
  get(buf, at, h.key);
  get(buf, at, h.count);
  std::uint64_t count = 1;
  for (int a = 0; a < 3; ++a) {
    if (h.dims[a] < 2 || h.dims[a] > 1024) corrupt(file, "bad dims");
    if (!std::isfinite(h.origin[a])) corrupt(file, "bad origin");
    count *= static_cast<std::uint64_t>(h.dims[a]);
  }
  if (h.count != count) corrupt(file, "node count does not match dims");
  if (!(h.spacing > 0.0) || !std::isfinite(h.spacing) || !(h.band >= 0.0) ||
      !std::isfinite(h.band) || !(h.lipschitz >= 0.0) || !std::isfinite(h.lipschitz))
    corrupt(file, "bad spacing, band or lipschitz");
  if (file_size != kHeaderBytes + 4 * count + 8)
    corrupt(file, "size " + std::to_string(file_size) + " does not match the header");
  return h;
}

void write_file(const SdfGrid& g, const std::filesystem::path& file, std::uint64_t key) {
  Header h;
  for (int a = 0; a < 3; ++a) {
    h.dims[a] = g.dims()[a];
    h.origin[a] = g.origin()[a];
  }
  h.spacing = g.spacing();
  h.band = g.band();
  h.lipschitz = g.lipschitz();
  h.key = key;
  h.count = g.data().size();
  unsigned char buf[kHeaderBytes];
  encode(h, buf);
  const std::size_t bytes = g.data().size() * sizeof(float);
  const std::uint64_t sum = fast_hash(g.data().data(), bytes, fnv1a(buf, kHeaderBytes));

  std::filesystem::path tmp = file;
  tmp += ".tmp." + std::to_string(::getpid());
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(buf), kHeaderBytes);
    out.write(reinterpret_cast<const char*>(g.data().data()), static_cast<std::streamsize>(bytes));
    out.write(reinterpret_cast<const char*>(&sum), sizeof sum);
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw InputError("cannot write SDF grid file " + tmp.string());
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw InputError("cannot rename SDF grid file to " + file.string());
  }
}

// Key of the cached grid: mesh bytes and the config fields that change the result (not threads).
std::uint64_t cache_key(const Mesh& mesh, const SdfGridConfig& c) {
  std::uint64_t h = fnv1a(kMagic, 8);
  h = fast_hash(mesh.vertices.data(), mesh.vertices.size() * sizeof(Eigen::Vector3d), h);
  h = fast_hash(mesh.triangles.data(), mesh.triangles.size() * sizeof(Eigen::Vector3i), h);
  const std::uint64_t nv = mesh.vertices.size(), nt = mesh.triangles.size();
  h = fnv1a(&nv, sizeof nv, h);
  h = fnv1a(&nt, sizeof nt, h);
  h = fnv1a(&c.resolution, sizeof c.resolution, h);
  h = fnv1a(&c.padding, sizeof c.padding, h);
  h = fnv1a(&c.band_voxels, sizeof c.band_voxels, h);
  // Mixed in only for the winding number, so ray-parity grids keep their keys and cache files.
  if (c.sign == SignMethod::winding_number) h = fnv1a("winding", 7, h);
  return fnv1a(&kVersion, sizeof kVersion, h);
}

std::uint64_t file_key(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char buf[kHeaderBytes];
  in.read(reinterpret_cast<char*>(buf), kHeaderBytes);
  if (!in) return 0;
  std::uint64_t key;
  std::memcpy(&key, buf + 64, 8);
  return key;
}

}  // namespace

void SdfGrid::save(const std::filesystem::path& file) const {
  write_file(*this, file, 0);
}

SdfGrid SdfGrid::load(const std::filesystem::path& file) {
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (ec) throw InputError("cannot read SDF grid file " + file.string() + ": " + ec.message());
  std::ifstream in(file, std::ios::binary);
  if (!in) throw InputError("cannot open SDF grid file " + file.string());
  unsigned char buf[kHeaderBytes];
  if (size < kHeaderBytes + 8 || !in.read(reinterpret_cast<char*>(buf), kHeaderBytes))
    corrupt(file, "truncated header");
  const Header h = decode(buf, size, file);
  SdfGrid g;
  g.data_.resize(h.count);
  const std::size_t bytes = h.count * sizeof(float);
  std::uint64_t stored = 0;
  if (!in.read(reinterpret_cast<char*>(g.data_.data()), static_cast<std::streamsize>(bytes)) ||
      !in.read(reinterpret_cast<char*>(&stored), sizeof stored))
    corrupt(file, "truncated data");
  if (fast_hash(g.data_.data(), bytes, fnv1a(buf, kHeaderBytes)) != stored)
    corrupt(file, "checksum mismatch");
  g.dims_ = Eigen::Vector3i(h.dims[0], h.dims[1], h.dims[2]);
  g.origin_ = Eigen::Vector3f(h.origin[0], h.origin[1], h.origin[2]);
  g.spacing_ = h.spacing;
  g.inv_spacing_ = static_cast<float>(1.0 / h.spacing);
  g.band_ = h.band;
  g.lipschitz_ = h.lipschitz;
  return g;
}

SdfGrid SdfGrid::build_cached(const Mesh& mesh, const SdfGridConfig& config,
                              const std::filesystem::path& cache_dir, SdfBuildStats* stats,
                              const std::atomic<bool>* stop) {
  const auto start = std::chrono::steady_clock::now();
  sdf_detail::validate(mesh, config);
  const std::uint64_t key = cache_key(mesh, config);
  char name[64];
  std::snprintf(name, sizeof name, "sdf-%016llx-r%d.bin", static_cast<unsigned long long>(key),
                config.resolution);
  const std::filesystem::path file = cache_dir / name;
  std::error_code ec;
  if (std::filesystem::is_regular_file(file, ec)) {
    try {
      SdfGrid g = load(file);
      if (file_key(file) == key) {
        if (stats) {
          *stats = SdfBuildStats{};
          stats->seconds =
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
          stats->cache_hit = true;
          stats->cache_file = file.string();
          stats->sign = config.sign;
        }
        return g;
      }
    } catch (const InputError&) {
      // Corrupt or foreign file: rebuild and overwrite it.
    }
  }
  SdfGrid g = build(mesh, config, stats, stop);  // Interrupted: nothing to write
  // The cache only saves time: an unwritable directory must not fail the build.
  bool written = false;
  try {
    std::filesystem::create_directories(cache_dir, ec);
    if (!ec) {
      write_file(g, file, key);
      written = true;
    }
  } catch (const InputError&) {
  }
  if (stats) {
    stats->cache_hit = false;
    stats->cache_file = written ? file.string() : std::string();
  }
  return g;
}

}  // namespace cmg
