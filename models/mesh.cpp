#include "models/mesh.h"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <array>
#include <assimp/Importer.hpp>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>
#include <tuple>
#include <unordered_map>

#include "models/atomic_file.h"
#include "models/error.h"
#include "models/mesh_repair.h"
#include "models/ply_reader.h"

namespace cmg {

Eigen::AlignedBox3d Mesh::bounds() const {
  Eigen::AlignedBox3d box;
  for (const auto& t : triangles)
    for (int c = 0; c < 3; ++c) box.extend(vertices[t[c]]);
  return box;
}

double Mesh::area() const {
  double a = 0.0;
  for (const auto& t : triangles)
    a += 0.5 * (vertices[t[1]] - vertices[t[0]]).cross(vertices[t[2]] - vertices[t[0]]).norm();
  return a;
}

double Mesh::volume() const {
  double v = 0.0;
  for (const auto& t : triangles)
    v += vertices[t[0]].dot(vertices[t[1]].cross(vertices[t[2]])) / 6.0;
  return v;
}

Eigen::Vector3d Mesh::centroid() const {
  // Solid centroid from signed tetrahedra against the bounding-box centre (better conditioned
  // than against the origin for meshes far from it).
  const Eigen::Vector3d o = bounds().center();
  double volume_sum = 0.0;
  Eigen::Vector3d moment = Eigen::Vector3d::Zero();
  double area_sum = 0.0;
  Eigen::Vector3d area_moment = Eigen::Vector3d::Zero();
  for (const auto& t : triangles) {
    const Eigen::Vector3d a = vertices[t[0]] - o, b = vertices[t[1]] - o, c = vertices[t[2]] - o;
    const double v = a.dot(b.cross(c)) / 6.0;
    volume_sum += v;
    moment += v * (a + b + c) / 4.0;
    const double ar = 0.5 * (b - a).cross(c - a).norm();
    area_sum += ar;
    area_moment += ar * (a + b + c) / 3.0;
  }
  const double scale = bounds().diagonal().norm();
  if (std::abs(volume_sum) > 1e-9 * scale * scale * scale) return o + moment / volume_sum;
  if (area_sum > 0) return o + area_moment / area_sum;
  return o;
}

Mesh Mesh::transformed(const Eigen::Isometry3d& transform) const {
  Mesh m = *this;
  for (auto& v : m.vertices) v = transform * v;
  return m;
}

Mesh Mesh::translated_scaled(const Eigen::Vector3d& translation, double scale) const {
  Mesh m = *this;
  for (auto& v : m.vertices) v = scale * (v + translation);
  return m;
}

const char* to_string(SignMethod method) {
  return method == SignMethod::ray_parity ? "ray parity" : "winding number";
}

std::string MeshReport::summary() const {
  std::ostringstream s;
  s << triangles << " triangles, " << vertices << " vertices";
  if (closed()) {
    s << ", watertight";
  } else {
    s << ", NOT watertight:";
    if (open_edges) s << " " << open_edges << " open edges";
    if (nonmanifold_edges) s << " " << nonmanifold_edges << " non-manifold edges";
    if (misoriented_edges) s << " " << misoriented_edges << " misoriented edges";
  }
  if (degenerate_triangles) s << ", " << degenerate_triangles << " degenerate triangles removed";
  if (duplicate_triangles) {
    s << ", " << duplicate_triangles << " duplicate triangles removed";
    if (twin_triangles) s << " (" << twin_triangles << " opposite-winding twins)";
  }
  if (repair.changed) s << "; repaired: " << repair_summary(*this);
  if (sign != SignMethod::ray_parity) s << "; sign by " << to_string(sign);
  return s.str();
}

void count_edge_defects(const Mesh& mesh, MeshReport& report) {
  // Key: (min vertex, max vertex). Value: number of uses, and signed traversal sum (+1 for
  // lo->hi, -1 for hi->lo); a consistently oriented manifold edge has sum 0.
  struct Use {
    int count = 0;
    int direction = 0;
  };
  std::unordered_map<std::uint64_t, Use> edges;
  edges.reserve(mesh.triangles.size() * 2);
  for (const auto& t : mesh.triangles) {
    for (int c = 0; c < 3; ++c) {
      const int a = t[c], b = t[(c + 1) % 3];
      const auto lo = static_cast<std::uint64_t>(std::min(a, b));
      const auto hi = static_cast<std::uint64_t>(std::max(a, b));
      Use& u = edges[(lo << 32) | hi];
      ++u.count;
      u.direction += (a < b) ? 1 : -1;
    }
  }
  report.open_edges = report.nonmanifold_edges = report.misoriented_edges = 0;
  for (const auto& [key, u] : edges) {
    if (u.count == 1)
      ++report.open_edges;
    else if (u.count > 2)
      ++report.nonmanifold_edges;
    else if (u.direction != 0)
      ++report.misoriented_edges;
  }
}

Mesh clean_mesh(const Mesh& input, MeshReport& report) {
  report.input_vertices = input.vertices.size();
  report.input_triangles = input.triangles.size();

  // Weld exactly coincident vertices (CAD exports repeat positions bit for bit).
  std::vector<int> order(input.vertices.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  auto less = [&](int a, int b) {
    const auto& p = input.vertices[a];
    const auto& q = input.vertices[b];
    return std::tie(p.x(), p.y(), p.z()) < std::tie(q.x(), q.y(), q.z());
  };
  std::sort(order.begin(), order.end(), less);
  std::vector<int> remap(input.vertices.size(), -1);
  std::vector<Eigen::Vector3d> welded;
  for (std::size_t n = 0; n < order.size(); ++n) {
    if (n == 0 || input.vertices[order[n]] != input.vertices[order[n - 1]])
      welded.push_back(input.vertices[order[n]]);
    remap[order[n]] = static_cast<int>(welded.size()) - 1;
  }
  report.welded_vertices = input.vertices.size() - welded.size();

  // Drop degenerate triangles (repeated index or zero area) and duplicates (same vertex set).
  Mesh out;
  // Key: sorted vertex indices; value: the first triangle's parity (an even rotation of the
  // sorted key or an odd one), so an opposite-winding twin is told from a plain duplicate.
  std::map<std::array<int, 3>, bool> seen;
  report.degenerate_triangles = report.duplicate_triangles = report.twin_triangles = 0;
  for (const auto& t0 : input.triangles) {
    for (int c = 0; c < 3; ++c) {
      if (t0[c] < 0 || static_cast<std::size_t>(t0[c]) >= input.vertices.size())
        throw InputError("triangle index " + std::to_string(t0[c]) + " out of range (" +
                         std::to_string(input.vertices.size()) + " vertices)");
    }
    const Eigen::Vector3i t(remap[t0[0]], remap[t0[1]], remap[t0[2]]);
    if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) {
      ++report.degenerate_triangles;
      continue;
    }
    const Eigen::Vector3d e1 = welded[t[1]] - welded[t[0]], e2 = welded[t[2]] - welded[t[0]];
    const double cross = e1.cross(e2).norm();
    if (!(cross > 1e-14 * e1.norm() * e2.norm())) {
      ++report.degenerate_triangles;
      continue;
    }
    std::array<int, 3> key{t[0], t[1], t[2]};
    std::sort(key.begin(), key.end());
    // (a, b, c) is an even permutation of its sorted order iff its smallest entry is followed
    // (cyclically) by the middle one.
    const int lowest = t[0] == key[0] ? 0 : (t[1] == key[0] ? 1 : 2);
    const bool even = t[(lowest + 1) % 3] == key[1];
    const auto [it, inserted] = seen.emplace(key, even);
    if (!inserted) {
      ++report.duplicate_triangles;
      report.twin_triangles += it->second != even;
      continue;
    }
    out.triangles.push_back(t);
  }

  // Compact: keep only referenced vertices.
  std::vector<int> used(welded.size(), -1);
  for (auto& t : out.triangles) {
    for (int c = 0; c < 3; ++c) {
      if (used[t[c]] < 0) {
        used[t[c]] = static_cast<int>(out.vertices.size());
        out.vertices.push_back(welded[t[c]]);
      }
      t[c] = used[t[c]];
    }
  }
  report.vertices = out.vertices.size();
  report.triangles = out.triangles.size();
  count_edge_defects(out, report);
  report.area = out.area();
  report.volume = out.volume();
  return out;
}

namespace {

// assimp's number parser reads "nan" and "inf" as ordinary numbers, so text formats are scanned
// first: any vertex coordinate token spelling a non-finite value is an error with its line.
void reject_non_finite_text(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  char head[4096];
  in.read(head, sizeof head);
  const std::streamsize n = in.gcount();
  for (std::streamsize i = 0; i < n; ++i)
    if (head[i] == '\0') return;  // binary file: assimp reads IEEE floats, checked afterwards
  in.clear();
  in.seekg(0);
  std::string line;
  std::size_t number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::istringstream tokens(line);
    std::string first;
    if (!(tokens >> first)) continue;
    std::string t = first;
    const bool vertex_line = first == "v" || first == "vertex";
    const bool numeric_line =
        !first.empty() && (std::isdigit(static_cast<unsigned char>(first[0])) || first[0] == '-' ||
                           first[0] == '+' || first[0] == '.' || first[0] == 'n' ||
                           first[0] == 'N' || first[0] == 'i' || first[0] == 'I');
    if (!vertex_line && !numeric_line) continue;
    do {
      std::string lower;
      for (char c : t) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
      if (!lower.empty() && (lower[0] == '-' || lower[0] == '+')) lower.erase(0, 1);
      if (lower == "nan" || lower.rfind("nan(", 0) == 0 || lower == "inf" || lower == "infinity" ||
          lower.find("#inf") != std::string::npos || lower.find("#ind") != std::string::npos)
        throw InputError("mesh " + file.string() + ": line " + std::to_string(number) +
                         " has a non-finite coordinate \"" + t + "\"");
    } while (tokens >> t);
  }
}

// assimp 5.2's COLLADA importer dereferenced null on a <float_array> without its count attribute,
// and allocated gigabytes or looped on bytes other than numbers in a <p> index list (found by
// fuzz_mesh_dae). Number lists are checked here first: every <float_array> has a count and holds
// numbers only; <p>, <vcount>, <h> and <int_array> hold integers only; counts are numbers.
void reject_malformed_collada_lists(const std::filesystem::path& file) {
  const std::string text = read_file(file);
  const std::string name = file.string();
  auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\r'; };
  // Every count and stride attribute is a whole number no larger than the file (each counted
  // item takes a byte at least): a count that is not a number made assimp read a null array.
  for (const std::string attribute : {"count=\"", "stride=\""}) {
    for (std::size_t at = text.find(attribute); at != std::string::npos;
         at = text.find(attribute, at + 1)) {
      if (at == 0 || !is_space(text[at - 1])) continue;
      const std::size_t begin = at + attribute.size(), end = text.find('"', begin);
      unsigned long long value = 0;
      const auto r = end == std::string::npos
                         ? std::from_chars_result{nullptr, std::errc::invalid_argument}
                         : std::from_chars(text.data() + begin, text.data() + end, value);
      if (r.ec != std::errc() || r.ptr != text.data() + end || value > text.size())
        throw InputError("mesh " + name + ": the attribute " +
                         attribute.substr(0, attribute.size() - 2) + " \"" +
                         text.substr(begin, std::min<std::size_t>(end - begin, 40)) +
                         "\" is not a whole number up to the file's size");
    }
  }
  for (const std::string tag : {"float_array", "p", "vcount", "h", "int_array"}) {
    const std::string open = "<" + tag, close = "</" + tag + ">";
    for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
      const std::size_t after = at + open.size();
      if (after >= text.size() ||
          !(is_space(text[after]) || text[after] == '>' || text[after] == '/'))
        continue;  // another tag that starts alike (<param>, <polylist>)
      const std::size_t tag_end = text.find('>', after);
      if (tag_end == std::string::npos) break;  // the XML parser reports it
      if (text[tag_end - 1] == '/') continue;   // <p/>: empty
      const std::string attributes = text.substr(after, tag_end - after);
      if (tag == "float_array" && attributes.find("count=\"") == std::string::npos)
        throw InputError("mesh " + name + ": a <float_array> has no count attribute");
      const std::size_t end = text.find(close, tag_end);
      if (end == std::string::npos)
        throw InputError("mesh " + name + ": a <" + tag + "> is not closed");
      for (std::size_t i = tag_end + 1; i < end;) {
        while (i < end && is_space(text[i])) ++i;
        std::size_t j = i;
        while (j < end && !is_space(text[j])) ++j;
        if (i == j) break;
        const char* first = text.data() + i;
        const char* last = text.data() + j;
        bool ok = false;
        if (tag == "float_array") {
          double v = 0;
          if (*first == '+') ++first;
          const auto r = std::from_chars(first, last, v);
          ok = r.ec == std::errc() && r.ptr == last;
        } else {
          long long v = 0;
          if (tag == "int_array" && *first == '+') ++first;
          const auto r = std::from_chars(first, last, v);
          ok = r.ec == std::errc() && r.ptr == last && (tag == "int_array" || v >= 0);
        }
        if (!ok)
          throw InputError("mesh " + name + ": <" + tag + "> holds \"" +
                           text.substr(i, std::min<std::size_t>(j - i, 40)) + "\", not " +
                           (tag == "float_array" ? "a number" : "an integer"));
        i = j;
      }
    }
  }
}

// assimp 5.2 trusts the counts in OFF headers: an OFF declaring 1e9 faces made it construct
// 16 GB of faces before reading any. Every element takes at least one byte of the file, so a
// count beyond the file's size is refused here (found by fuzz_mesh_off; PLY's reader checks its
// own counts, models/ply_reader.h).
void reject_impossible_off_counts(const std::filesystem::path& file, std::uintmax_t size) {
  const std::string name = file.string();
  auto check_count = [&](const std::string& what, const std::string& token) {
    if (token.empty() || !std::isdigit(static_cast<unsigned char>(token[0]))) return;
    const unsigned long long count = std::strtoull(token.c_str(), nullptr, 10);
    if (count > size)
      throw InputError("mesh " + name + ": its header declares " + token + " " + what +
                       " but the file has only " + std::to_string(size) + " bytes");
  };
  std::ifstream in(file, std::ios::binary);
  std::string line;
  // "OFF" (or COFF, NOFF, ...), then "vertices faces edges", possibly on the same line, and
  // assimp also reads a count glued to the keyword ("OFF2147483647": 24 GB, found by
  // fuzz_mesh_off).
  std::vector<std::string> tokens;
  while (tokens.size() < 3 && std::getline(in, line)) {
    if (line.find_first_not_of(" \t\r") == std::string::npos || line[0] == '#') continue;
    std::istringstream words(line);
    for (std::string w; tokens.size() < 3 && words >> w;) {
      const std::size_t off = tokens.empty() ? w.find("OFF") : std::string::npos;
      if (off != std::string::npos && off + 3 < w.size()) {
        tokens.push_back(w.substr(0, off + 3));
        tokens.push_back(w.substr(off + 3));
      } else {
        tokens.push_back(w);
      }
    }
  }
  if (tokens.size() == 3 && tokens[0].size() >= 3 &&
      tokens[0].compare(tokens[0].size() - 3, 3, "OFF") == 0) {
    check_count("vertices", tokens[1]);
    check_count("faces", tokens[2]);
  }
}

// Every format but PLY (models/ply_reader.h says why) goes through assimp.
Mesh read_with_assimp(const std::filesystem::path& file) {
  const std::string name = file.string();
  Assimp::Importer importer;
  // Normals and colours are dropped so that STL's per-face vertices weld; we weld again ourselves.
  importer.SetPropertyInteger(AI_CONFIG_PP_RVC_FLAGS, aiComponent_NORMALS | aiComponent_COLORS |
                                                          aiComponent_TEXCOORDS |
                                                          aiComponent_TANGENTS_AND_BITANGENTS);
  // The scene is validated before any other step touches it (found by fuzz_mesh_ply when PLY
  // still went through assimp): ValidateDataStructure refuses faces that index past the vertices
  // (the next steps read out of bounds), and a face without indices, which it lets through,
  // aborts Triangulate's assert.
  const aiScene* scene = importer.ReadFile(name, aiProcess_ValidateDataStructure);
  if (!scene || !scene->mRootNode)
    throw InputError("cannot read mesh " + name + ": " + importer.GetErrorString());
  for (unsigned m = 0; m < scene->mNumMeshes; ++m)
    for (unsigned f = 0; f < scene->mMeshes[m]->mNumFaces; ++f)
      if (scene->mMeshes[m]->mFaces[f].mNumIndices == 0)
        throw InputError("mesh " + name + ": face " + std::to_string(f) + " has no vertices");
  scene = importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices |
                                       aiProcess_RemoveComponent | aiProcess_PreTransformVertices);
  if (!scene || !scene->mRootNode)
    throw InputError("cannot read mesh " + name + ": " + importer.GetErrorString());

  Mesh raw;
  for (unsigned m = 0; m < scene->mNumMeshes; ++m) {
    const aiMesh* mesh = scene->mMeshes[m];
    const int base = static_cast<int>(raw.vertices.size());
    for (unsigned v = 0; v < mesh->mNumVertices; ++v) {
      const aiVector3D& p = mesh->mVertices[v];
      raw.vertices.emplace_back(p.x, p.y, p.z);
    }
    for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
      const aiFace& face = mesh->mFaces[f];
      if (face.mNumIndices != 3) continue;  // points and lines carry no surface
      raw.triangles.emplace_back(base + static_cast<int>(face.mIndices[0]),
                                 base + static_cast<int>(face.mIndices[1]),
                                 base + static_cast<int>(face.mIndices[2]));
    }
  }
  return raw;
}

}  // namespace

Mesh load_mesh(const std::filesystem::path& file, MeshReport& report) {
  const std::string name = file.string();
  std::error_code ec;
  if (!std::filesystem::exists(file, ec)) throw InputError("mesh file not found: " + name);
  if (std::filesystem::is_directory(file, ec))
    throw InputError("mesh path is a directory, not a file: " + name);
  const std::uintmax_t size = std::filesystem::file_size(file, ec);
  if (size == 0) throw InputError("mesh file is empty: " + name);
  {
    std::ifstream probe(file, std::ios::binary);
    if (!probe) throw InputError("mesh file cannot be opened: " + name);
  }

  reject_non_finite_text(file);
  std::string extension = file.extension().string();
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (extension == ".off") reject_impossible_off_counts(file, size);
  if (extension == ".dae") reject_malformed_collada_lists(file);
  Mesh raw = extension == ".ply" ? read_ply(file) : read_with_assimp(file);
  for (std::size_t v = 0; v < raw.vertices.size(); ++v) {
    const Eigen::Vector3d& p = raw.vertices[v];
    if (!p.allFinite()) {
      std::ostringstream s;
      s << "mesh " << name << ": vertex " << v << " has a non-finite coordinate (" << p.x() << ", "
        << p.y() << ", " << p.z() << ")";
      throw InputError(s.str());
    }
    if (!(p.cwiseAbs().maxCoeff() <= kMaxCoordinate)) {
      std::ostringstream s;
      s << "mesh " << name << ": vertex " << v << " (" << p.x() << ", " << p.y() << ", " << p.z()
        << ") is too far from the origin (a coordinate beyond " << kMaxCoordinate
        << "): check the units";
      throw InputError(s.str());
    }
  }
  if (raw.triangles.empty()) throw InputError("mesh " + name + " has no triangles");

  Mesh clean;
  try {
    clean = clean_mesh(raw, report);
  } catch (const InputError& e) {
    throw InputError("mesh " + name + ": " + e.what());
  }
  report.source = name;
  if (clean.triangles.empty())
    throw InputError("mesh " + name + ": all " + std::to_string(raw.triangles.size()) +
                     " triangles are degenerate");
  return repair_mesh(clean, report);
}

void write_obj(const Mesh& mesh, const std::filesystem::path& file) {
  std::ostringstream s;
  s.precision(17);
  for (const auto& v : mesh.vertices) s << "v " << v.x() << ' ' << v.y() << ' ' << v.z() << '\n';
  for (const auto& t : mesh.triangles)
    s << "f " << t[0] + 1 << ' ' << t[1] + 1 << ' ' << t[2] + 1 << '\n';
  write_file_atomic(file, s.str());
}

}  // namespace cmg
