// On-disk cache of decompositions: pieces-<hash>.bin, keyed by the mesh bytes and every config
// field. Layout (little-endian): "CMGPCS01", u32 pieces, per piece {u32 nv, nv x 3 f64,
// u32 nf, nf x 3 i32}, u32 ntri, ntri x i32 triangle_piece, u32 n, n bytes of fidelity JSON.
#include <chrono>
#include <cstring>
#include <stdexcept>

#include "models/atomic_file.h"
#include "models/error.h"
#include "sim/convex_decomposition.h"

namespace cmg::sim {
namespace {

constexpr char kMagic[8] = {'C', 'M', 'G', 'P', 'C', 'S', '0', '2'};

struct Hasher {
  std::uint64_t h = 1469598103934665603ull;
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  template <class T>
  void value(const T& v) {
    bytes(&v, sizeof v);
  }
};

// Bump when the decomposition method changes, so old cache files are not reused.
constexpr std::uint32_t kMethodVersion = 4;

std::uint64_t cache_key(const Mesh& mesh, const DecompositionConfig& c) {
  Hasher h;
  h.value(kMethodVersion);
  for (const auto& v : mesh.vertices) h.bytes(v.data(), 3 * sizeof(double));
  for (const auto& t : mesh.triangles) h.bytes(t.data(), 3 * sizeof(int));
  h.value(c.max_bulge);
  h.value(c.max_thickness);
  h.value(c.min_thickness);
  h.value(c.wall_fraction);
  h.value(c.max_patch_triangles);
  h.value(c.sample_spacing);
  h.value(c.coverage_samples);
  h.value(c.coverage_tolerance);
  h.value(c.seed);
  return h.h;
}

class Writer {
 public:
  template <class T>
  void put(const T& v) {
    out.append(reinterpret_cast<const char*>(&v), sizeof v);
  }
  std::string out;
};

class Reader {
 public:
  explicit Reader(const std::string& s) : s_(s) {}
  template <class T>
  T get() {
    if (pos_ + sizeof(T) > s_.size()) throw std::runtime_error("truncated");
    T v;
    std::memcpy(&v, s_.data() + pos_, sizeof v);
    pos_ += sizeof v;
    return v;
  }
  std::string get_string(std::size_t n) {
    if (pos_ + n > s_.size()) throw std::runtime_error("truncated");
    std::string r = s_.substr(pos_, n);
    pos_ += n;
    return r;
  }
  bool done() const { return pos_ == s_.size(); }

 private:
  const std::string& s_;
  std::size_t pos_ = 0;
};

std::string serialize(const Decomposition& d) {
  Writer w;
  w.out.append(kMagic, sizeof kMagic);
  w.put(static_cast<std::uint32_t>(d.pieces.size()));
  for (const auto& p : d.pieces) {
    w.put(static_cast<std::uint32_t>(p.vertices.size()));
    for (const auto& v : p.vertices) w.put(v.x()), w.put(v.y()), w.put(v.z());
    w.put(static_cast<std::uint32_t>(p.faces.size()));
    for (const auto& f : p.faces) w.put(f.x()), w.put(f.y()), w.put(f.z());
  }
  w.put(static_cast<std::uint32_t>(d.triangle_piece.size()));
  for (int t : d.triangle_piece) w.put(static_cast<std::int32_t>(t));
  const std::string fid = nlohmann::json(d.fidelity).dump();
  w.put(static_cast<std::uint32_t>(fid.size()));
  w.out += fid;
  return w.out;
}

Decomposition deserialize(const std::string& s) {
  Reader r(s);
  if (r.get_string(sizeof kMagic) != std::string(kMagic, sizeof kMagic))
    throw std::runtime_error("bad magic");
  Decomposition d;
  const auto np = r.get<std::uint32_t>();
  for (std::uint32_t i = 0; i < np; ++i) {
    std::vector<Eigen::Vector3d> verts(r.get<std::uint32_t>());
    for (auto& v : verts) {
      const double x = r.get<double>(), y = r.get<double>(), z = r.get<double>();
      v = {x, y, z};
    }
    std::vector<Eigen::Vector3i> faces(r.get<std::uint32_t>());
    for (auto& f : faces) {
      const int a = r.get<int>(), b = r.get<int>(), c = r.get<int>();
      if (std::min({a, b, c}) < 0 || std::max({a, b, c}) >= static_cast<int>(verts.size()))
        throw std::runtime_error("bad face index");
      f = {a, b, c};
    }
    d.pieces.push_back(piece_from_faces(std::move(verts), std::move(faces)));
  }
  d.triangle_piece.resize(r.get<std::uint32_t>());
  for (auto& t : d.triangle_piece) t = r.get<std::int32_t>();
  const auto j = nlohmann::json::parse(r.get_string(r.get<std::uint32_t>()));
  if (!r.done()) throw std::runtime_error("trailing bytes");
  d.fidelity = j.get<PartFidelity>();
  auto& f = d.fidelity;
  if (f.pieces != static_cast<int>(d.pieces.size())) throw std::runtime_error("piece count");
  return d;
}

}  // namespace

Decomposition decompose_cached(const Mesh& mesh, const DecompositionConfig& config,
                               const std::filesystem::path& cache_dir) {
  const auto t0 = std::chrono::steady_clock::now();
  auto finish = [&](Decomposition d, bool hit) {
    d.fidelity.cache_hit = hit;
    if (hit)
      d.fidelity.seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return d;
  };
  std::filesystem::path file;
  if (!cache_dir.empty()) {
    char name[40];
    std::snprintf(name, sizeof name, "pieces-%016llx.bin",
                  static_cast<unsigned long long>(cache_key(mesh, config)));
    file = cache_dir / name;
    std::error_code ec;
    if (std::filesystem::exists(file, ec)) {
      try {
        Decomposition d = deserialize(read_file(file));
        if (d.triangle_piece.size() == mesh.triangles.size()) return finish(std::move(d), true);
      } catch (const std::exception&) {
        // Corrupt or foreign file: rebuild below and overwrite it.
      }
    }
  }
  Decomposition d = decompose(mesh, config);
  measure_fidelity(mesh, d, config);
  if (!file.empty()) {
    try {
      write_file_atomic(file, serialize(d));
    } catch (const InputError&) {
      // The cache only saves time.
    }
  }
  return finish(std::move(d), false);
}

}  // namespace cmg::sim
