#include "sim/convex_decomposition.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iterator>
#include <map>
#include <optional>
#include <queue>
#include <random>

#include "models/surface_sampler.h"
#include "sim/mesh_query.h"

namespace cmg::sim {
namespace {

using Eigen::Vector3d;
using Eigen::Vector4d;

struct Context {
  const Mesh& mesh;
  const DecompositionConfig& cfg;
  MeshQuery query;
  std::vector<double> thickness;            ///< per vertex
  std::vector<Vector3d> inner;              ///< per vertex: v - thickness * normal
  std::vector<std::vector<int>> neighbors;  ///< triangles sharing an edge
  std::vector<Vector4d> tri_plane;
  std::vector<int> owner;      ///< triangle -> patch, -1 free
  std::vector<int> rejected;   ///< triangle -> patch that rejected it
  std::vector<char> in_piece;  ///< scratch: triangles of the piece being emitted
  Decomposition out;

  Context(const Mesh& m, const DecompositionConfig& c) : mesh(m), cfg(c), query(m) {}
  double tol() const { return 0.5 * cfg.max_bulge; }
};

void prepare(Context& cx) {
  const Mesh& m = cx.mesh;
  const auto& cfg = cx.cfg;
  const int nv = static_cast<int>(m.vertices.size()), nt = static_cast<int>(m.triangles.size());
  cx.thickness.assign(nv, cfg.min_thickness);
  cx.inner.resize(nv);
  for (int v = 0; v < nv; ++v) {
    const Vector3d n = cx.query.vertex_normal(v);
    if (n.squaredNorm() < 0.5) {
      cx.inner[v] = m.vertices[v];
      continue;
    }
    // Wall thickness along the inward normal; the shell takes a fraction of it.
    const double reach = cfg.max_thickness / cfg.wall_fraction * 2.0;
    const double wall = cx.query.raycast(m.vertices[v] - 1e-7 * n, -n, reach);
    cx.thickness[v] = std::clamp(cfg.wall_fraction * wall, cfg.min_thickness, cfg.max_thickness);
    cx.inner[v] = m.vertices[v] - cx.thickness[v] * n;
  }
  cx.tri_plane.resize(nt);
  std::map<std::pair<int, int>, std::vector<int>> edges;
  for (int t = 0; t < nt; ++t) {
    const auto& tri = m.triangles[t];
    const Vector3d& n = cx.query.face_normal(t);
    cx.tri_plane[t] << n, n.dot(m.vertices[tri[0]]);
    for (int k = 0; k < 3; ++k) {
      const int a = tri[k], b = tri[(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back(t);
    }
  }
  cx.neighbors.assign(nt, {});
  for (const auto& [e, ts] : edges)
    for (int a : ts)
      for (int b : ts)
        if (a != b) cx.neighbors[a].push_back(b);
  cx.owner.assign(nt, -1);
  cx.rejected.assign(nt, -1);
  cx.in_piece.assign(nt, 0);
}

// A patch under construction: its triangles (in order added), vertex set and planes.
struct Patch {
  int id;
  std::vector<int> tris;
  std::vector<int> verts;
  std::vector<Vector4d> planes;
  std::vector<int>* vert_mark;  ///< vertex -> patch id when in the patch
};

void add_triangle(Context& cx, Patch& p, int t) {
  p.tris.push_back(t);
  cx.owner[t] = p.id;
  for (int k = 0; k < 3; ++k) {
    const int v = cx.mesh.triangles[t][k];
    if ((*p.vert_mark)[v] != p.id) {
      (*p.vert_mark)[v] = p.id;
      p.verts.push_back(v);
    }
  }
  const Vector4d& pl = cx.tri_plane[t];
  const bool known = std::any_of(p.planes.begin(), p.planes.end(), [&](const Vector4d& q) {
    return (q - pl).cwiseAbs().maxCoeff() < 1e-9;
  });
  if (!known && pl.head<3>().squaredNorm() > 0.5) p.planes.push_back(pl);
}

// Every patch point (vertex and its inner copy) behind every patch plane, within tolerance.
bool keeps_convex(const Context& cx, const Patch& p, int t) {
  const double tol = cx.tol();
  const Vector4d& pl = cx.tri_plane[t];
  for (int v : p.verts)
    if (pl.head<3>().dot(cx.mesh.vertices[v]) - pl[3] > tol ||
        pl.head<3>().dot(cx.inner[v]) - pl[3] > tol)
      return false;
  for (int k = 0; k < 3; ++k) {
    const int v = cx.mesh.triangles[t][k];
    if ((*p.vert_mark)[v] == p.id) continue;
    for (const Vector3d* x : {&cx.mesh.vertices[v], &cx.inner[v]}) {
      if (pl.head<3>().dot(*x) - pl[3] > tol) return false;
      for (const auto& q : p.planes)
        if (q.head<3>().dot(*x) - q[3] > tol) return false;
    }
  }
  return true;
}

// The patch's vertices and their inner copies. `thickness_scale` thins the shell; with
// `face_offset` a single triangle is pushed along its own normal instead of the vertex normals.
std::vector<Vector3d> patch_points(const Context& cx, const std::vector<int>& tris,
                                   double thickness_scale = 1.0, bool face_offset = false) {
  std::vector<int> vs;
  for (int t : tris)
    for (int k = 0; k < 3; ++k) vs.push_back(cx.mesh.triangles[t][k]);
  std::sort(vs.begin(), vs.end());
  vs.erase(std::unique(vs.begin(), vs.end()), vs.end());
  std::vector<Vector3d> pts;
  pts.reserve(2 * vs.size());
  for (int v : vs) {
    pts.push_back(cx.mesh.vertices[v]);
    const Vector3d offset = face_offset ? Vector3d(-cx.thickness[v] * cx.query.face_normal(tris[0]))
                                        : Vector3d(cx.inner[v] - cx.mesh.vertices[v]);
    pts.push_back(cx.mesh.vertices[v] + thickness_scale * offset);
  }
  return pts;
}

// No triangle other than `own` (marked in cx.in_piece or owned by patch `id`) reaches deeper
// than the tolerance into the hull.
bool hull_is_clear(const Context& cx, const ConvexPiece& hull, int id) {
  std::vector<int> near;
  cx.query.triangles_in_box(hull.box, near);
  for (int t : near) {
    if (cx.in_piece[t] || (id >= 0 && cx.owner[t] == id)) continue;
    const auto& tri = cx.mesh.triangles[t];
    if (triangle_enters(hull, cx.mesh.vertices[tri[0]], cx.mesh.vertices[tri[1]],
                        cx.mesh.vertices[tri[2]], cx.tol()))
      return false;
  }
  return true;
}

bool patch_is_clear(const Context& cx, const Patch& p) {
  const auto hull = convex_hull(patch_points(cx, p.tris));
  return hull && hull_is_clear(cx, *hull, p.id);
}

// Greedy growth from `seed`, flattest neighbours first. The hull test is costly, so it runs at
// checkpoints (doubling sizes); a failed checkpoint reverts to the last good one and retries with
// half the step until the one offending triangle is found and rejected.
std::vector<int> grow_patch(Context& cx, int seed, int id, std::vector<int>& vert_mark) {
  Patch p{id, {}, {}, {}, &vert_mark};
  const Vector3d seed_normal = cx.query.face_normal(seed);
  using Item = std::pair<double, long>;  // (priority, -insertion order) as a max-heap key
  std::priority_queue<std::pair<Item, int>> queue;
  long counter = 0;
  auto push_neighbors = [&](int t) {
    for (int n : cx.neighbors[t])
      if (cx.owner[n] < 0 && cx.rejected[n] != id)
        queue.push({{cx.query.face_normal(n).dot(seed_normal), -counter++}, n});
  };
  auto rebuild = [&](std::size_t keep) {
    for (std::size_t i = keep; i < p.tris.size(); ++i) cx.owner[p.tris[i]] = -1;
    std::vector<int> tris(p.tris.begin(), p.tris.begin() + keep);
    for (int v : p.verts) vert_mark[v] = -1;
    p.tris.clear();
    p.verts.clear();
    p.planes.clear();
    queue = {};
    for (int t : tris) add_triangle(cx, p, t);
    for (int t : tris) push_neighbors(t);
  };
  add_triangle(cx, p, seed);
  push_neighbors(seed);
  std::size_t good = 1, step = 1, next_check = 2;
  const std::size_t max_size = static_cast<std::size_t>(cx.cfg.max_patch_triangles);
  while (true) {
    bool added = false;
    while (!queue.empty()) {
      const int t = queue.top().second;
      queue.pop();
      if (cx.owner[t] >= 0 || cx.rejected[t] == id) continue;
      if (!keeps_convex(cx, p, t)) {
        cx.rejected[t] = id;
        continue;
      }
      add_triangle(cx, p, t);
      push_neighbors(t);
      added = true;
      break;
    }
    const bool exhausted = !added || p.tris.size() >= max_size;
    if (p.tris.size() > good && (p.tris.size() >= next_check || exhausted)) {
      if (patch_is_clear(cx, p)) {
        good = p.tris.size();
        step *= 2;
        if (exhausted) break;  // full (max_patch_triangles) or nothing left to add
      } else if (p.tris.size() - good == 1) {
        const int culprit = p.tris.back();
        rebuild(good);
        cx.rejected[culprit] = id;
        step = 1;
      } else {
        step = std::max<std::size_t>(1, (p.tris.size() - good) / 2);
        rebuild(good);
      }
      next_check = good + step;
      continue;
    }
    if (exhausted) break;
  }
  return p.tris;
}

// Largest signed distance of samples on the piece's surface (vertices, face centres, points
// along the edges and `spacing`-dense random points). Stops early above `stop`.
double sample_bulge(const MeshQuery& q, const ConvexPiece& piece, double spacing,
                    std::mt19937_64& rng, double stop, std::size_t* count = nullptr) {
  double worst = -1e300;
  std::size_t n = 0;
  auto test = [&](const Vector3d& x) {
    ++n;
    worst = std::max(worst, q.signed_distance(x));
    return worst > stop;
  };
  std::uniform_real_distribution<double> u(0.0, 1.0);
  bool done = false;
  for (const auto& v : piece.vertices)
    if ((done = test(v))) break;
  for (std::size_t f = 0; f < piece.faces.size() && !done; ++f) {
    const Vector3d& a = piece.vertices[piece.faces[f][0]];
    const Vector3d& b = piece.vertices[piece.faces[f][1]];
    const Vector3d& c = piece.vertices[piece.faces[f][2]];
    if ((done = test((a + b + c) / 3.0))) break;
    // Along the edges too: slivers bulge along their length, where area samples are sparse.
    for (const auto& [p, q] : {std::pair{&a, &b}, std::pair{&b, &c}, std::pair{&c, &a}}) {
      const int m = static_cast<int>(std::ceil((*q - *p).norm() / spacing));
      for (int i = 1; i < m && !done; ++i) done = test(*p + (*q - *p) * (double(i) / m));
    }
    if (done) break;
    const double area = 0.5 * (b - a).cross(c - a).norm();
    const int k = std::max(4, static_cast<int>(std::ceil(area / (spacing * spacing))));
    for (int i = 0; i < k && !done; ++i) {
      double s = u(rng), t = u(rng);
      if (s + t > 1) s = 1 - s, t = 1 - t;
      done = test(a + s * (b - a) + t * (c - a));
    }
  }
  if (count) *count += n;
  return worst;
}

// Makes pieces of a patch, splitting it (median of triangle centres along the longest axis)
// while its hull bulges more than allowed or another triangle enters it; a single triangle gets
// a thinner shell instead, then a prism along its own normal.
void emit(Context& cx, const std::vector<int>& tris, std::mt19937_64& rng) {
  const double limit = cx.cfg.max_bulge;
  // A patch gets one try; a single triangle halves its shell down to a tenth of min_thickness,
  // first along the vertex normals, then as a prism along its own normal.
  double thickest = 0.0;
  for (int k = 0; k < 3; ++k)
    thickest = std::max(thickest, cx.thickness[cx.mesh.triangles[tris[0]][k]]);
  std::optional<ConvexPiece> fallback;
  double fallback_bulge = 1e300;
  for (int face = 0; face < (tris.size() > 1 ? 1 : 2); ++face)
    for (double scale = 1.0; tris.size() > 1 || scale * thickest >= 0.1 * cx.cfg.min_thickness;
         scale *= 0.5) {
      auto hull = convex_hull(patch_points(cx, tris, scale, face == 1));
      if (hull) {
        for (int t : tris) cx.in_piece[t] = 1;
        const double bulge = sample_bulge(cx.query, *hull, cx.cfg.sample_spacing, rng, limit);
        const bool ok = bulge <= limit && hull_is_clear(cx, *hull, -1);
        for (int t : tris) cx.in_piece[t] = 0;
        if (ok) {
          for (int t : tris) cx.owner[t] = static_cast<int>(cx.out.pieces.size());
          cx.out.pieces.push_back(std::move(*hull));
          return;
        }
        if (bulge < fallback_bulge) fallback_bulge = bulge, fallback = std::move(hull);
      }
      if (tris.size() > 1) break;
    }
  if (tris.size() == 1) {
    if (fallback) {
      cx.owner[tris[0]] = static_cast<int>(cx.out.pieces.size());
      cx.out.pieces.push_back(std::move(*fallback));
      ++cx.out.fidelity.unresolved_pieces;
    } else {
      cx.owner[tris[0]] = -1;
      ++cx.out.fidelity.dropped_pieces;
    }
    return;
  }
  Eigen::AlignedBox3d box;
  std::vector<Vector3d> centre(tris.size());
  for (std::size_t i = 0; i < tris.size(); ++i) {
    const auto& tri = cx.mesh.triangles[tris[i]];
    centre[i] =
        (cx.mesh.vertices[tri[0]] + cx.mesh.vertices[tri[1]] + cx.mesh.vertices[tri[2]]) / 3;
    box.extend(centre[i]);
  }
  int axis;
  box.sizes().maxCoeff(&axis);
  std::vector<std::size_t> idx(tris.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  const std::size_t mid = idx.size() / 2;
  std::nth_element(idx.begin(), idx.begin() + mid, idx.end(),
                   [&](std::size_t a, std::size_t b) { return centre[a][axis] < centre[b][axis]; });
  std::vector<int> left, right;
  for (std::size_t i = 0; i < idx.size(); ++i) (i < mid ? left : right).push_back(tris[idx[i]]);
  emit(cx, left, rng);
  emit(cx, right, rng);
}

}  // namespace

nlohmann::json to_json(const PartFidelity& f, double to_input) {
  nlohmann::json j = f;
  j["max_bulge_input_units"] = f.max_bulge * to_input;
  j["max_miss_input_units"] = f.max_miss * to_input;
  return j;
}

Decomposition decompose(const Mesh& mesh, const DecompositionConfig& config) {
  const auto t0 = std::chrono::steady_clock::now();
  Context cx(mesh, config);
  prepare(cx);
  const int nt = static_cast<int>(mesh.triangles.size());
  // Largest triangles seed first: big flat faces become whole pieces.
  std::vector<int> seeds(nt);
  std::vector<double> area(nt);
  for (int t = 0; t < nt; ++t) {
    seeds[t] = t;
    const auto& tri = mesh.triangles[t];
    area[t] = (mesh.vertices[tri[1]] - mesh.vertices[tri[0]])
                  .cross(mesh.vertices[tri[2]] - mesh.vertices[tri[0]])
                  .norm();
  }
  std::stable_sort(seeds.begin(), seeds.end(), [&](int a, int b) { return area[a] > area[b]; });
  std::vector<std::vector<int>> patches;
  std::vector<int> vert_mark(mesh.vertices.size(), -1);
  for (int s : seeds)
    if (cx.owner[s] < 0) {
      const int id = static_cast<int>(patches.size());
      patches.push_back(grow_patch(cx, s, id, vert_mark));
    }
  std::mt19937_64 rng(config.seed);
  for (const auto& p : patches) emit(cx, p, rng);
  cx.out.triangle_piece = cx.owner;

  auto& f = cx.out.fidelity;
  f.pieces = static_cast<int>(cx.out.pieces.size());
  std::vector<double> th = cx.thickness;
  std::sort(th.begin(), th.end());
  f.min_thickness = th.empty() ? 0.0 : th.front();
  f.median_thickness = th.empty() ? 0.0 : th[th.size() / 2];
  f.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return std::move(cx.out);
}

void measure_fidelity(const Mesh& mesh, Decomposition& d, const DecompositionConfig& config) {
  const MeshQuery q(mesh);
  auto& f = d.fidelity;
  const int np = static_cast<int>(d.pieces.size());
  f.pieces = np;
  std::vector<double> piece_bulge(np, 0.0);
  std::vector<std::size_t> counts(np, 0);
#pragma omp parallel for schedule(dynamic)
  for (int i = 0; i < np; ++i) {
    std::mt19937_64 rng(config.seed + 1 + 7919ull * static_cast<std::uint64_t>(i));
    piece_bulge[i] =
        std::max(0.0, sample_bulge(q, d.pieces[i], config.sample_spacing, rng, 1e300, &counts[i]));
  }
  f.max_bulge = 0.0;
  f.mean_piece_bulge = 0.0;
  f.bulge_samples = 0;
  f.max_piece_vertices = 0;
  f.total_vertices = 0;
  for (int i = 0; i < np; ++i) {
    f.max_bulge = std::max(f.max_bulge, piece_bulge[i]);
    f.mean_piece_bulge += piece_bulge[i] / np;
    f.bulge_samples += counts[i];
    const int nv = static_cast<int>(d.pieces[i].vertices.size());
    f.max_piece_vertices = std::max(f.max_piece_vertices, nv);
    f.total_vertices += nv;
  }

  // Coverage: a true-surface point is covered when some piece holds it (within tolerance);
  // the piece made from its own triangle is tried first.
  const SurfaceSamples s = sample_surface(mesh, config.coverage_samples, config.seed + 2);
  int missed = 0;
  double max_miss = 0.0;
  const double tol = config.coverage_tolerance;
  for (std::size_t i = 0; i < s.points.size(); ++i) {
    const Vector3d p = s.points[i].cast<double>();
    const int own = s.triangles[i] < static_cast<int>(d.triangle_piece.size())
                        ? d.triangle_piece[s.triangles[i]]
                        : -1;
    if (own >= 0 && d.pieces[own].plane_distance(p) <= tol) continue;
    double best = 1e300;
    for (const auto& piece : d.pieces) {
      if (piece.box.exteriorDistance(p) > std::min(best, tol)) continue;
      best = std::min(best, piece.plane_distance(p));
      if (best <= tol) break;
    }
    if (best > tol) {
      ++missed;
      max_miss = std::max(max_miss, std::min(best, 1e3));
    }
  }
  f.missed_area_fraction = s.points.empty() ? 0.0 : double(missed) / s.points.size();
  f.max_miss = max_miss;
}

ConvexPiece piece_from_faces(std::vector<Vector3d> vertices, std::vector<Eigen::Vector3i> faces) {
  ConvexPiece p;
  p.vertices = std::move(vertices);
  p.faces = std::move(faces);
  for (const auto& v : p.vertices) p.box.extend(v);
  for (const auto& f : p.faces) {
    const Vector3d& a = p.vertices[f[0]];
    const Vector3d n = (p.vertices[f[1]] - a).cross(p.vertices[f[2]] - a);
    if (n.norm() <= 0) continue;
    const Vector4d plane(n.normalized().x(), n.normalized().y(), n.normalized().z(),
                         n.normalized().dot(a));
    const bool known = std::any_of(p.planes.begin(), p.planes.end(), [&](const Vector4d& q) {
      return (q - plane).cwiseAbs().maxCoeff() < 1e-12;
    });
    if (!known) p.planes.push_back(plane);
  }
  return p;
}

}  // namespace cmg::sim
