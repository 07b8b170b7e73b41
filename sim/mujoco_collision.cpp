// Mesh-mesh narrowphase for MuJoCo 2.2 through its public table mjCOLLISIONFUNC. MuJoCo's own
// function uses MPR, whose depth follows the line between the two pieces' centres: a long peg
// 0.01 away from a wall piece whose centre lies far below it was reported 0.026 deep (dynamic runs
// then pushed it off the path). Here: GJK distance while apart (EPA on margin-swept shapes, tried
// first, converged slowly on their curved boundary) and libccd's EPA depth once they overlap.
#include <ccd/ccd.h>
#include <mujoco/mujoco.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <vector>

#include "sim/mujoco_scene.h"
#include "sim/triangle.h"

namespace cmg::sim {
namespace {

struct Shape {
  const float* vert;
  int nvert;
  const int* graph;  // MuJoCo's hull graph of the mesh, or null
  const mjtNum* pos;
  const mjtNum* mat;  // row-major, local -> world
  double radius;      // sphere sweep
  mutable int warm;   // hill-climbing start (local hull vertex)
};

Shape make_shape(const mjModel* m, const mjData* d, int g, double radius) {
  const int mesh = m->geom_dataid[g];
  const int adr = m->mesh_graphadr[mesh];
  Shape s{m->mesh_vert + 3 * m->mesh_vertadr[mesh],
          m->mesh_vertnum[mesh],
          adr >= 0 ? m->mesh_graph + adr : nullptr,
          d->geom_xpos + 3 * g,
          d->geom_xmat + 9 * g,
          radius,
          0};
  return s;
}

double dot(const float* v, const double* w) {
  return v[0] * w[0] + v[1] * w[1] + v[2] * w[2];
}

// Index of the vertex farthest along `w` (local frame). With the hull graph
// ([numvert, numface, edge address[numvert], global id[numvert], -1 terminated neighbour lists])
// this climbs from the previous answer, a few dot products instead of one per vertex.
int farthest(const Shape& s, const double* w) {
  if (!s.graph || s.nvert <= 32) {  // small hulls: a plain scan beats the graph walk
    int best = 0;
    double best_dot = -1e300;
    for (int i = 0; i < s.nvert; ++i)
      if (const double d = dot(s.vert + 3 * i, w); d > best_dot) best_dot = d, best = i;
    return best;
  }
  const int nv = s.graph[0];
  const int* edge_adr = s.graph + 2;
  const int* global = edge_adr + nv;
  const int* edges = global + nv;
  int cur = s.warm;
  double best = dot(s.vert + 3 * global[cur], w);
  for (bool moved = true; moved;) {
    moved = false;
    for (int k = edge_adr[cur]; edges[k] >= 0; ++k)
      if (const double d = dot(s.vert + 3 * global[edges[k]], w); d > best) {
        best = d, cur = edges[k], moved = true;
      }
  }
  s.warm = cur;
  return global[cur];
}

void support(const void* obj, const ccd_vec3_t* dir, ccd_vec3_t* out) {
  const Shape& s = *static_cast<const Shape*>(obj);
  const double* w = dir->v;
  const double* R = s.mat;
  const double local[3] = {R[0] * w[0] + R[3] * w[1] + R[6] * w[2],
                           R[1] * w[0] + R[4] * w[1] + R[7] * w[2],
                           R[2] * w[0] + R[5] * w[1] + R[8] * w[2]};
  const float* v = s.vert + 3 * farthest(s, local);
  const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]);
  for (int k = 0; k < 3; ++k)
    out->v[k] = s.pos[k] + R[3 * k] * v[0] + R[3 * k + 1] * v[1] + R[3 * k + 2] * v[2] +
                (norm > 0 ? s.radius * w[k] / norm : 0.0);
}

// MuJoCo moves each mesh's frame to its volume centroid, which lies inside the hull.
void centre(const void* obj, ccd_vec3_t* out) {
  const Shape& s = *static_cast<const Shape*>(obj);
  for (int k = 0; k < 3; ++k) out->v[k] = s.pos[k];
}

using V = Eigen::Vector3d;

// World-frame support point of a shape (no sweep) in direction d.
V support_point(const Shape& s, const V& d) {
  ccd_vec3_t dir{{d.x(), d.y(), d.z()}}, out;
  support(&s, &dir, &out);
  return {out.v[0], out.v[1], out.v[2]};
}

struct Vertex {
  V w, a, b;  // w = a - b, a on shape A, b on shape B
};

// Replaces the simplex by the smallest sub-simplex holding its point closest to the origin;
// `v` is that point and `l` its weights (in the kept vertices' order). False when the origin is
// inside the tetrahedron: the shapes intersect.
bool reduce(std::vector<Vertex>& s, V& v, double l[4]) {
  double t[4] = {1, 0, 0, 0};
  if (s.size() == 2) {
    const V e = s[1].w - s[0].w;
    const double u = std::clamp(-s[0].w.dot(e) / std::max(e.squaredNorm(), 1e-300), 0.0, 1.0);
    t[0] = 1 - u, t[1] = u;
  } else if (s.size() == 3) {
    closest_on_triangle(V::Zero(), s[0].w, s[1].w, s[2].w, t);
  } else if (s.size() == 4) {
    // The faces the origin lies outside of (away from the opposite vertex); the nearest wins.
    // A flat tetrahedron (ties in the support points of parallel faces) has no inside: all its
    // faces are candidates.
    static const int face[4][3] = {{1, 2, 3}, {0, 2, 3}, {0, 1, 3}, {0, 1, 2}};
    const V e1 = s[1].w - s[0].w, e2 = s[2].w - s[0].w, e3 = s[3].w - s[0].w;
    const double scale = std::max({e1.squaredNorm(), e2.squaredNorm(), e3.squaredNorm()});
    const bool flat = std::abs(e1.dot(e2.cross(e3))) <= 1e-9 * scale * std::sqrt(scale);
    double best = 1e300;
    for (int f = 0; f < 4; ++f) {
      const V& p = s[face[f][0]].w;
      const V n = (s[face[f][1]].w - p).cross(s[face[f][2]].w - p);
      if (!flat && (-p).dot(n) * (s[f].w - p).dot(n) >= 0) continue;
      double u[3];
      closest_on_triangle(V::Zero(), p, s[face[f][1]].w, s[face[f][2]].w, u);
      const V q = u[0] * p + u[1] * s[face[f][1]].w + u[2] * s[face[f][2]].w;
      if (q.squaredNorm() < best) {
        best = q.squaredNorm();
        t[0] = t[1] = t[2] = t[3] = 0;
        for (int k = 0; k < 3; ++k) t[face[f][k]] = u[k];
      }
    }
    if (best == 1e300) return false;
  }
  std::size_t n = 0;
  v = V::Zero();
  for (std::size_t i = 0; i < s.size(); ++i)
    if (t[i] > 0) {
      v += t[i] * s[i].w;
      l[n] = t[i];
      s[n++] = s[i];
    }
  s.resize(n);
  return true;
}

// GJK distance between the unswept shapes. Returns false when they intersect (or touch);
// otherwise the distance (1e300 when a separating plane beyond the margin ended the search)
// and the witness points on A and B.
bool gjk_distance(const Shape& A, const Shape& B, double margin, double& dist, V& pa, V& pb) {
  std::vector<Vertex> s;
  s.reserve(4);
  double l[4] = {1, 0, 0, 0};
  V v(A.pos[0] - B.pos[0], A.pos[1] - B.pos[1], A.pos[2] - B.pos[2]);
  if (v.squaredNorm() < 1e-24) v = V::UnitX();
  for (int iter = 0; iter < 64; ++iter) {
    const V a = support_point(A, -v), b = support_point(B, v);
    const V w = a - b;
    const double vv = v.squaredNorm(), vw = v.dot(w);
    if (!s.empty()) {
      if (vw > 0 && vw * vw > margin * margin * vv) {
        dist = 1e300;
        return true;
      }
      if (vv - vw <= 1e-12 * vv) break;  // upper and lower bound within 1e-12 relative
    }
    s.push_back({w, a, b});
    if (!reduce(s, v, l) || v.squaredNorm() < 1e-24) return false;
  }
  pa = pb = V::Zero();
  for (std::size_t i = 0; i < s.size(); ++i) pa += l[i] * s[i].a, pb += l[i] * s[i].b;
  dist = (pa - pb).norm();
  return true;
}

void set_contact(mjContact* con, double dist, V n, const V& pos) {
  con->dist = dist;
  n.normalize();
  const V t1 = (std::abs(n.x()) < 0.9 ? V::UnitX() : V::UnitY()).cross(n).normalized();
  const V t2 = n.cross(t1);
  for (int k = 0; k < 3; ++k) {
    con->pos[k] = pos[k];
    con->frame[k] = n[k];  // MuJoCo's normal points from geom1 to geom2
    con->frame[3 + k] = t1[k];
    con->frame[6 + k] = t2[k];
  }
}

// Apart: GJK distance (stops as soon as a separating plane is beyond the margin). Overlapping:
// EPA depth on the polytopes. Both exact up to 1e-6 relative / libccd's EPA tolerance.
int mesh_mesh_epa(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                  mjtNum margin) {
  const Shape a = make_shape(m, d, g1, 0.0), b = make_shape(m, d, g2, 0.0);
  double dist;
  V pa = V::Zero(), pb = V::Zero();
  if (gjk_distance(a, b, margin, dist, pa, pb) && dist > 1e-12) {
    if (dist > margin) return 0;
    set_contact(con, dist, pb - pa, 0.5 * (pa + pb));
    return 1;
  }
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = support;
  ccd.support2 = support;
  ccd.center1 = centre;
  ccd.center2 = centre;
  ccd.max_iterations = 500;
  ccd.epa_tolerance = 1e-7;
  ccd_real_t depth;
  ccd_vec3_t dir, pos;
  if (ccdGJKPenetration(&a, &b, &ccd, &depth, &dir, &pos) != 0) return 0;
  // dir moves geom2 out of geom1.
  const V n(dir.v[0], dir.v[1], dir.v[2]);
  if (!(n.norm() > 0)) return 0;
  set_contact(con, -depth, n, V(pos.v[0], pos.v[1], pos.v[2]));
  return 1;
}

mjfCollision builtin_mesh_mesh() {
  static const mjfCollision original = mjCOLLISIONFUNC[mjGEOM_MESH][mjGEOM_MESH];
  return original;
}

}  // namespace

namespace {
std::mutex table_mutex;
bool table_chosen = false;
std::atomic<mjfCollision> chosen{nullptr};
thread_local long found_contacts = 0;

// The chosen narrowphase, counting what it finds (narrowphase_contacts).
int counting_mesh_mesh(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                       mjtNum margin) {
  const int n = chosen.load(std::memory_order_relaxed)(m, d, con, g1, g2, margin);
  found_contacts += n;
  return n;
}

void set_table(Narrowphase n) {
  const mjfCollision builtin = builtin_mesh_mesh();
  chosen = n == Narrowphase::kEpa ? mesh_mesh_epa : builtin;
  mjCOLLISIONFUNC[mjGEOM_MESH][mjGEOM_MESH] = counting_mesh_mesh;
}
}  // namespace

long narrowphase_contacts() {
  return found_contacts;
}

void set_mesh_narrowphase(Narrowphase n) {
  std::lock_guard<std::mutex> lock(table_mutex);
  table_chosen = true;
  set_table(n);
}

void use_default_narrowphase() {
  std::lock_guard<std::mutex> lock(table_mutex);
  if (!table_chosen) set_table(Narrowphase::kEpa);
  table_chosen = true;
}

const char* narrowphase_name(Narrowphase n) {
  return n == Narrowphase::kEpa ? "epa" : "mpr";
}

}  // namespace cmg::sim
