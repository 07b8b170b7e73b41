// Mesh-mesh narrowphase for MuJoCo 2.2 through its public table mjCOLLISIONFUNC. MuJoCo's own
// function uses MPR, whose depth follows the line between the two pieces' centres: a long peg
// 0.01 away from a wall piece whose centre lies far below it was reported 0.026 deep (dynamic runs
// then pushed it off the path). GJK + EPA (libccd) on the pieces swept by margin / 2 gives the
// minimal-translation depth: inflated depth = margin - distance, exact for convex polytopes.
#include <ccd/ccd.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <mutex>

#include "sim/mujoco_scene.h"

namespace cmg::sim {
namespace {

struct Shape {
  const float* vert;
  int nvert;
  const int* graph;  // MuJoCo's hull graph of the mesh, or null
  const mjtNum* pos;
  const mjtNum* mat;  // row-major, local -> world
  double radius;      // sphere sweep
  double centre[3];   // local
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
          {0, 0, 0},
          0};
  for (int i = 0; i < s.nvert; ++i)
    for (int k = 0; k < 3; ++k) s.centre[k] += s.vert[3 * i + k] / s.nvert;
  return s;
}

double dot(const float* v, const double* w) {
  return v[0] * w[0] + v[1] * w[1] + v[2] * w[2];
}

// Index of the vertex farthest along `w` (local frame). With the hull graph
// ([numvert, numface, edge address[numvert], global id[numvert], -1 terminated neighbour lists])
// this climbs from the previous answer, a few dot products instead of one per vertex.
int farthest(const Shape& s, const double* w) {
  if (!s.graph) {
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

void centre(const void* obj, ccd_vec3_t* out) {
  const Shape& s = *static_cast<const Shape*>(obj);
  const double* c = s.centre;
  for (int k = 0; k < 3; ++k)
    out->v[k] = s.pos[k] + s.mat[3 * k] * c[0] + s.mat[3 * k + 1] * c[1] + s.mat[3 * k + 2] * c[2];
}

int mesh_mesh_epa(const mjModel* m, const mjData* d, mjContact* con, int g1, int g2,
                  mjtNum margin) {
  const Shape a = make_shape(m, d, g1, 0.5 * margin), b = make_shape(m, d, g2, 0.5 * margin);
  ccd_t ccd;
  CCD_INIT(&ccd);
  ccd.support1 = support;
  ccd.support2 = support;
  ccd.center1 = centre;
  ccd.center2 = centre;
  ccd.max_iterations = 500;
  ccd.epa_tolerance = 1e-6;
  ccd_real_t depth;
  ccd_vec3_t dir, pos;
  if (ccdGJKPenetration(&a, &b, &ccd, &depth, &dir, &pos) != 0) return 0;
  con->dist = margin - depth;
  // dir moves geom2 out of geom1: MuJoCo's normal, which points from geom1 to geom2.
  double n[3] = {dir.v[0], dir.v[1], dir.v[2]};
  const double len = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  if (!(len > 0)) return 0;
  for (double& x : n) x /= len;
  // Tangents: any orthonormal pair.
  const double h[3] = {std::abs(n[0]) < 0.9 ? 1.0 : 0.0, std::abs(n[0]) < 0.9 ? 0.0 : 1.0, 0.0};
  double t1[3] = {n[1] * h[2] - n[2] * h[1], n[2] * h[0] - n[0] * h[2], n[0] * h[1] - n[1] * h[0]};
  const double l1 = std::sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
  for (double& x : t1) x /= l1;
  const double t2[3] = {n[1] * t1[2] - n[2] * t1[1], n[2] * t1[0] - n[0] * t1[2],
                        n[0] * t1[1] - n[1] * t1[0]};
  for (int k = 0; k < 3; ++k) {
    con->pos[k] = pos.v[k];
    con->frame[k] = n[k];
    con->frame[3 + k] = t1[k];
    con->frame[6 + k] = t2[k];
  }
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

void set_table(Narrowphase n) {
  const mjfCollision builtin = builtin_mesh_mesh();
  mjCOLLISIONFUNC[mjGEOM_MESH][mjGEOM_MESH] = n == Narrowphase::kEpa ? mesh_mesh_epa : builtin;
}
}  // namespace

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
