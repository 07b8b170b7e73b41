// Built-in puzzle generators: closed oriented meshes, exact volumes, the clearance at the start
// pose measured by brute force, far goals, the solution's key waypoints, meshing helpers
// (registry, parameter errors and scene files: test_puzzle_registry.cpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <map>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>

#include "models/error.h"
#include "models/mesh.h"
#include "models/puzzle_meshing.h"
#include "models/puzzles.h"

namespace cmg {
namespace {

using Eigen::Vector3d;
using json = nlohmann::json;
constexpr double kPi = std::numbers::pi;

// ---------------------------------------------------------------------------------------------
// Brute-force geometry, independent of the planner's SDF code.

Vector3d closest_on_triangle(const Vector3d& p, const Vector3d& a, const Vector3d& b,
                             const Vector3d& c) {
  // Ericson, Real-Time Collision Detection, 5.1.5.
  const Vector3d ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vector3d bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + d1 / (d1 - d3) * ab;
  const Vector3d cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + d2 / (d2 - d6) * ac;
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    return b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b);
  }
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// A mesh prepared for many distance and inside queries.
class Query {
 public:
  explicit Query(const Mesh& mesh) : mesh_(mesh) {
    // Ray direction deliberately generic so rays never run along the rectilinear faces/edges.
    dir_ = Vector3d(0.5377, 0.3141, 0.7826).normalized();
    e1_ = dir_.unitOrthogonal();
    e2_ = dir_.cross(e1_);
    for (const auto& t : mesh.triangles) {
      const Vector3d& a = mesh.vertices[t[0]];
      const Vector3d& b = mesh.vertices[t[1]];
      const Vector3d& c = mesh.vertices[t[2]];
      const Vector3d m = (a + b + c) / 3.0;
      centers_.push_back(m);
      radii_.push_back(std::max({(a - m).norm(), (b - m).norm(), (c - m).norm()}));
      Tri2 q;
      for (int k = 0; k < 3; ++k) {
        const Vector3d& v = mesh.vertices[t[k]];
        q.u[k] = v.dot(e1_);
        q.v[k] = v.dot(e2_);
        q.d[k] = v.dot(dir_);
      }
      tris_.push_back(q);
    }
  }

  // Unsigned distance: the nearest vertex gives an upper bound, bounding spheres cull the rest.
  double distance(const Vector3d& p) const {
    double best2 = std::numeric_limits<double>::infinity();
    for (const auto& v : mesh_.vertices) best2 = std::min(best2, (p - v).squaredNorm());
    double best = std::sqrt(best2);
    for (std::size_t i = 0; i < centers_.size(); ++i) {
      const double reach = best + radii_[i];
      if ((p - centers_[i]).squaredNorm() >= reach * reach) continue;
      const auto& t = mesh_.triangles[i];
      const Vector3d q =
          closest_on_triangle(p, mesh_.vertices[t[0]], mesh_.vertices[t[1]], mesh_.vertices[t[2]]);
      best = std::min(best, (p - q).norm());
    }
    return best;
  }

  // Ray parity along the generic direction.
  bool inside(const Vector3d& p) const {
    const double pu = p.dot(e1_), pv = p.dot(e2_), pd = p.dot(dir_);
    int crossings = 0;
    for (const Tri2& t : tris_) {
      if (pu < std::min({t.u[0], t.u[1], t.u[2]}) || pu > std::max({t.u[0], t.u[1], t.u[2]}) ||
          pv < std::min({t.v[0], t.v[1], t.v[2]}) || pv > std::max({t.v[0], t.v[1], t.v[2]})) {
        continue;
      }
      double w[3];
      for (int k = 0; k < 3; ++k) {
        const int a = (k + 1) % 3, b = (k + 2) % 3;
        w[k] = (t.u[b] - t.u[a]) * (pv - t.v[a]) - (t.v[b] - t.v[a]) * (pu - t.u[a]);
      }
      const bool all_pos = w[0] > 0 && w[1] > 0 && w[2] > 0;
      const bool all_neg = w[0] < 0 && w[1] < 0 && w[2] < 0;
      if (!all_pos && !all_neg) continue;
      const double depth = (w[0] * t.d[0] + w[1] * t.d[1] + w[2] * t.d[2]) / (w[0] + w[1] + w[2]);
      if (depth > pd) ++crossings;
    }
    return crossings % 2 == 1;
  }

 private:
  struct Tri2 {
    double u[3], v[3], d[3];
  };
  const Mesh& mesh_;
  Vector3d dir_, e1_, e2_;
  std::vector<Vector3d> centers_;
  std::vector<double> radii_;
  std::vector<Tri2> tris_;
};

// Area-weighted uniform surface samples with a fixed seed.
std::vector<Vector3d> sample_surface(const Mesh& mesh, int count, unsigned seed) {
  std::vector<double> cumulative;
  double total = 0.0;
  for (const auto& t : mesh.triangles) {
    const Vector3d& a = mesh.vertices[t[0]];
    total += 0.5 * (mesh.vertices[t[1]] - a).cross(mesh.vertices[t[2]] - a).norm();
    cumulative.push_back(total);
  }
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  std::vector<Vector3d> out;
  for (int i = 0; i < count; ++i) {
    const double pick = uniform(rng) * total;
    const std::size_t k = std::min<std::size_t>(
        std::lower_bound(cumulative.begin(), cumulative.end(), pick) - cumulative.begin(),
        mesh.triangles.size() - 1);
    const auto& t = mesh.triangles[k];
    const double s = std::sqrt(uniform(rng)), r = uniform(rng);
    out.push_back((1 - s) * mesh.vertices[t[0]] + s * (1 - r) * mesh.vertices[t[1]] +
                  s * r * mesh.vertices[t[2]]);
  }
  return out;
}

Mesh place(const Mesh& mesh, const Pose& pose) {
  Mesh m = mesh;
  const Eigen::Isometry3d t = pose.isometry();
  for (auto& v : m.vertices) v = t * v;
  return m;
}

struct Contact {
  double min_distance = std::numeric_limits<double>::infinity();
  int inside = 0;  // samples of either surface inside the other part
};

// Samples both surfaces (each against the other part) so that neither part can hide inside the
// other; the sampled minimum is an upper bound of the true mesh distance.
Contact measure(const Mesh& fixed, const Mesh& moving_local, const Pose& pose, int samples = 6000) {
  const Mesh moving = place(moving_local, pose);
  const Query qf(fixed), qm(moving);
  Contact c;
  for (const Vector3d& p : sample_surface(moving, samples, 7)) {
    c.min_distance = std::min(c.min_distance, qf.distance(p));
    c.inside += qf.inside(p);
  }
  for (const Vector3d& p : sample_surface(fixed, samples, 11)) {
    c.min_distance = std::min(c.min_distance, qm.distance(p));
    c.inside += qm.inside(p);
  }
  return c;
}

bool penetrates(const Puzzle& z, const Pose& pose) {
  const Contact c = measure(z.static_part, z.moving_part, pose, 4000);
  return c.inside > 0 || c.min_distance < 1e-9;
}

// Each vertex's incident triangles must form one fan (one closed cycle of link edges): catches
// surfaces touching at a single vertex, which edge counts cannot see.
int nonmanifold_vertices(const Mesh& mesh) {
  std::vector<std::map<int, int>> link(mesh.vertices.size());  // vertex -> (a -> b) link edges
  std::vector<int> bad(mesh.vertices.size(), 0);
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) {
      auto& l = link[t[k]];
      if (!l.emplace(t[(k + 1) % 3], t[(k + 2) % 3]).second) bad[t[k]] = 1;
    }
  }
  int count = 0;
  for (std::size_t v = 0; v < link.size(); ++v) {
    const auto& l = link[v];
    if (l.empty()) continue;
    std::size_t steps = 0;
    int at = l.begin()->first;
    do {
      const auto it = l.find(at);
      if (it == l.end()) break;
      at = it->second;
      ++steps;
    } while (at != l.begin()->first && steps <= l.size());
    if (bad[v] || steps != l.size() || at != l.begin()->first) ++count;
  }
  return count;
}

Pose pose_at(const Vector3d& position, const Eigen::Quaterniond& q) {
  Pose p;
  p.position = position;
  p.orientation = q;
  return p;
}

Eigen::Quaterniond about(const Vector3d& axis, double angle) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(angle, axis.normalized()));
}

// ---------------------------------------------------------------------------------------------
// Expected volumes. The tessellated solids have closed-form volumes: a prism of an inscribed
// n-gon, and a discrete revolution of a polygon through angle step s per wedge, which is the
// smooth revolution scaled by sin(s)/s (each slice is a chord-bounded sector).

struct Volumes {
  double static_mesh, moving_mesh;      // exact for the polyhedra the generators build
  double static_smooth, moving_smooth;  // of the ideal curved solids
  double static_tol, moving_tol;        // |mesh - smooth| bound from tessellation factors
};

Volumes expected_volumes(const std::string& type, const json& p) {
  const auto g = [&](const char* k) { return p.at(k).get<double>(); };
  Volumes v{};
  if (type == "peg_in_hole") {
    const double hole = g("peg_width") + 2 * g("clearance");
    v.static_mesh = v.static_smooth =
        g("block_size") * g("block_size") * g("block_height") - hole * hole * g("hole_depth");
    v.moving_mesh = v.moving_smooth = g("peg_width") * g("peg_width") * g("peg_length");
  } else if (type == "twisted_slots") {
    const double t = g("wall_thickness"), l = g("chamber_length"), w = g("chamber_width"),
                 h = g("chamber_height"), a = g("antechamber_length"), c = g("clearance");
    const double slot = (g("key_width") + 2 * c) * (g("key_thickness") + 2 * c) * t;
    const double outer_x = l + 2 * t + (a > 0 ? a + t : 0.0);
    v.static_mesh = v.static_smooth =
        outer_x * (w + 2 * t) * (h + 2 * t) - (l + a) * w * h - 2 * slot;
    v.moving_mesh = v.moving_smooth = g("key_length") * g("key_width") * g("key_thickness");
  } else {
    const double r = g("rod_radius"), rb = g("bend_radius"), th = g("bend_angle_deg") * kPi / 180;
    const double fr = g("flange_radius"), ft = g("flange_thickness");
    const double a = g("ring_tube_radius"), major = r + g("clearance") + a;
    const int n = p.at("rod_segments").get<int>(), na = p.at("arc_segments").get<int>();
    const int m = p.at("ring_segments").get<int>(), k = p.at("tube_segments").get<int>();
    const double straight = g("first_length") - ft + g("second_length");
    const double step = th / na;
    v.static_mesh = meshing::inscribed_polygon_area(fr, n) * ft +
                    meshing::inscribed_polygon_area(r, n) * (straight + na * std::sin(step) * rb);
    v.static_smooth = kPi * fr * fr * ft + kPi * r * r * (straight + rb * th);
    v.moving_mesh = m * std::sin(2 * kPi / m) * major * meshing::inscribed_polygon_area(a, k);
    v.moving_smooth = 2 * kPi * kPi * major * a * a;
    const auto polygon_deficit = [](int s) { return 1 - s * std::sin(2 * kPi / s) / (2 * kPi); };
    v.static_tol = v.static_smooth * (polygon_deficit(n) + (1 - std::sin(step) / step));
    v.moving_tol = v.moving_smooth * (polygon_deficit(m) + polygon_deficit(k));
  }
  return v;
}

// ---------------------------------------------------------------------------------------------

struct Case {
  std::string type;
  double clearance;
};

// "c100" for clearance 0.01 (built with += : GCC 12 warns spuriously on "c" + std::string).
std::string clearance_tag(double c) {
  std::string s = "c";
  s += std::to_string(static_cast<int>(std::lround(c * 1e4)));
  return s;
}

std::string case_name(const testing::TestParamInfo<Case>& info) {
  return info.param.type + "_" + clearance_tag(info.param.clearance);
}

void PrintTo(const Case& c, std::ostream* os) {
  *os << c.type << " clearance " << c.clearance;
}

class PuzzleCase : public testing::TestWithParam<Case> {
 protected:
  Puzzle make() const {
    return generate_puzzle(GetParam().type, {{"clearance", GetParam().clearance}});
  }
};

const std::vector<Case> kCases = {
    {"peg_in_hole", 0.01},   {"peg_in_hole", 0.004},   {"peg_in_hole", 0.03},
    {"twisted_slots", 0.01}, {"twisted_slots", 0.004}, {"twisted_slots", 0.03},
    {"ring_on_rod", 0.01},   {"ring_on_rod", 0.004},   {"ring_on_rod", 0.03}};

TEST_P(PuzzleCase, MeshesAreClosedManifoldAndOutward) {
  const Puzzle z = make();
  for (const Mesh* m : {&z.static_part, &z.moving_part}) {
    MeshReport report;
    count_edge_defects(*m, report);
    EXPECT_EQ(report.open_edges, 0u);
    EXPECT_EQ(report.nonmanifold_edges, 0u);
    EXPECT_EQ(report.misoriented_edges, 0u);
    EXPECT_EQ(nonmanifold_vertices(*m), 0);
    EXPECT_GT(m->volume(), 0.0);
    EXPECT_LT(m->triangles.size(), 20000u);
    // Welded already: cleaning changes nothing.
    MeshReport clean;
    const Mesh c = clean_mesh(*m, clean);
    EXPECT_EQ(clean.welded_vertices, 0u);
    EXPECT_EQ(clean.degenerate_triangles, 0u);
    EXPECT_EQ(clean.duplicate_triangles, 0u);
    EXPECT_EQ(c.triangles.size(), m->triangles.size());
  }
}

TEST_P(PuzzleCase, VolumesMatchAnalytic) {
  const Puzzle z = make();
  const Volumes v = expected_volumes(z.type, z.parameters);
  EXPECT_NEAR(z.static_part.volume(), v.static_mesh, 1e-9 * v.static_mesh);
  EXPECT_NEAR(z.moving_part.volume(), v.moving_mesh, 1e-9 * v.moving_mesh);
  EXPECT_NEAR(z.static_part.volume(), v.static_smooth, v.static_tol + 1e-12);
  EXPECT_NEAR(z.moving_part.volume(), v.moving_smooth, v.moving_tol + 1e-12);
  // Tessellation is fine (a 32-gon tube section still loses 0.6% of its area).
  EXPECT_LT(v.static_tol, 1e-2 * v.static_smooth);
  EXPECT_LT(v.moving_tol, 1e-2 * v.moving_smooth);
}

TEST_P(PuzzleCase, StartHasTheRequestedClearanceByBruteForce) {
  const Puzzle z = make();
  const double c = GetParam().clearance;
  const Contact contact = measure(z.static_part, z.moving_part, z.start);
  std::ostringstream shown;
  shown << std::setprecision(8) << contact.min_distance;
  RecordProperty("min_distance", shown.str());  // visible with --gtest_output
  EXPECT_EQ(contact.inside, 0);
  EXPECT_GE(contact.min_distance, 0.5 * c);
  EXPECT_LE(contact.min_distance, 1.5 * c);
  if (z.type == "ring_on_rod") {
    // The hole polygon's chords come inwards by at most their sagitta; the rod polygon is
    // inscribed (only farther). Vertices are exactly c apart, so the minimum is at most c.
    const double hole = z.parameters["rod_radius"].get<double>() + c;
    const int m = z.parameters["ring_segments"].get<int>();
    EXPECT_GE(contact.min_distance, c - meshing::sagitta(hole, 2 * kPi / m) - 1e-9);
    EXPECT_LE(contact.min_distance, 1.05 * c);
  } else {
    // Flat faces exactly c apart, sampled densely.
    EXPECT_NEAR(contact.min_distance, c, 1e-9);
  }
  EXPECT_TRUE(z.start.orientation.isApprox(Eigen::Quaterniond::Identity()));
}

TEST_P(PuzzleCase, GoalIsFarAndIdentity) {
  const Puzzle z = make();
  const Contact contact = measure(z.static_part, z.moving_part, z.goal, 2000);
  EXPECT_EQ(contact.inside, 0);
  EXPECT_GT(contact.min_distance, 0.5);
  EXPECT_TRUE(z.goal.orientation.isApprox(Eigen::Quaterniond::Identity()));
  // The assembled pair spans about 2 units (like the benchmark datasets).
  Eigen::AlignedBox3d box = z.static_part.bounds();
  box.extend(place(z.moving_part, z.start).bounds());
  EXPECT_GT(box.diagonal().norm(), 1.6);
  EXPECT_LT(box.diagonal().norm(), 2.4);
}

INSTANTIATE_TEST_SUITE_P(Puzzle, PuzzleCase, testing::ValuesIn(kCases), case_name);

// ---------------------------------------------------------------------------------------------
// The solution's key configurations: the narrow passages are where the description says.

class PuzzleWaypoints : public testing::TestWithParam<double> {};

TEST_P(PuzzleWaypoints, PegOnlyTranslatesAlongTheAxis) {
  const double c = GetParam();
  const Puzzle z = generate_puzzle("peg_in_hole", {{"clearance", c}});
  const Vector3d s = z.start.position;
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  EXPECT_TRUE(penetrates(z, pose_at(s + Vector3d(2 * c, 0, 0), id)));
  EXPECT_TRUE(penetrates(z, pose_at(s + Vector3d(0, 0, -2 * c), id)));
  EXPECT_TRUE(penetrates(z, pose_at(s, about(Vector3d::UnitZ(), 15 * kPi / 180))));
  EXPECT_TRUE(penetrates(z, pose_at(s, about(Vector3d::UnitX(), 5 * kPi / 180))));
  // Halfway out along +z is still exactly c from the walls.
  const Contact half = measure(z.static_part, z.moving_part, pose_at(s + Vector3d(0, 0, 0.4), id));
  EXPECT_EQ(half.inside, 0);
  EXPECT_NEAR(half.min_distance, c, 1e-9);
}

TEST_P(PuzzleWaypoints, KeyPushTurnPush) {
  const double c = GetParam();
  const Puzzle z = generate_puzzle("twisted_slots", {{"clearance", c}});
  const json& p = z.parameters;
  const double xin = 0.5 * p["chamber_length"].get<double>(), t = p["wall_thickness"].get<double>();
  const double kl = p["key_length"].get<double>();
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  const Eigen::Quaterniond quarter = about(Vector3d::UnitX(), kPi / 2);
  // Threaded in slot 1 it cannot turn; pulled back out of slot 1 it hits the closed antechamber.
  EXPECT_TRUE(penetrates(z, pose_at(z.start.position, about(Vector3d::UnitX(), 15 * kPi / 180))));
  EXPECT_TRUE(penetrates(z, pose_at(z.start.position - Vector3d(0.5 * (kl + t) + 1e-3, 0, 0), id)));
  // Inside the chamber it turns freely.
  for (double angle : {0.0, kPi / 4, kPi / 2}) {
    const Contact free = measure(z.static_part, z.moving_part,
                                 pose_at(Vector3d::Zero(), about(Vector3d::UnitX(), angle)), 3000);
    EXPECT_EQ(free.inside, 0) << angle;
    EXPECT_GT(free.min_distance, 0.05) << angle;
  }
  // Slot 2 accepts the key turned by 90 degrees only, with the same clearance.
  const Vector3d slot2(xin + 0.5 * t, 0, 0);
  const Contact through = measure(z.static_part, z.moving_part, pose_at(slot2, quarter));
  EXPECT_EQ(through.inside, 0);
  EXPECT_NEAR(through.min_distance, c, 1e-9);
  EXPECT_TRUE(penetrates(z, pose_at(slot2, id)));
}

TEST_P(PuzzleWaypoints, RingTurnsWithTheBend) {
  const double c = GetParam();
  const Puzzle z = generate_puzzle("ring_on_rod", {{"clearance", c}});
  const json& p = z.parameters;
  const double r = p["rod_radius"].get<double>(), rb = p["bend_radius"].get<double>();
  const double th = p["bend_angle_deg"].get<double>() * kPi / 180,
               l1 = p["first_length"].get<double>();
  const int na = p["arc_segments"].get<int>(), m = p["ring_segments"].get<int>();
  const Eigen::Quaterniond id = Eigen::Quaterniond::Identity();
  const auto arc = [&](double alpha) {
    return Vector3d(l1 + rb * std::sin(alpha), rb - rb * std::cos(alpha), 0);
  };
  const double error = meshing::sagitta(rb + r, th / na) + meshing::sagitta(r + c, 2 * kPi / m);
  // Mid-bend (on a section), perpendicular to the rod: clearance c up to tessellation.
  const double mid = th * (na / 2) / na;
  const Contact bend =
      measure(z.static_part, z.moving_part, pose_at(arc(mid), about(Vector3d::UnitZ(), mid)));
  EXPECT_EQ(bend.inside, 0);
  EXPECT_GE(bend.min_distance, c - error - 1e-9);
  EXPECT_LE(bend.min_distance, 1.1 * c + error);
  // Not turned with the bend, it jams.
  EXPECT_TRUE(penetrates(z, pose_at(arc(mid), id)));
  // On the last straight segment, turned by the full bend angle.
  const Vector3d tangent(std::cos(th), std::sin(th), 0);
  const Vector3d last = arc(th) + 0.5 * p["second_length"].get<double>() * tangent;
  const Contact end =
      measure(z.static_part, z.moving_part, pose_at(last, about(Vector3d::UnitZ(), th)));
  EXPECT_EQ(end.inside, 0);
  EXPECT_GE(end.min_distance, c - meshing::sagitta(r + c, 2 * kPi / m) - 1e-9);
  EXPECT_LE(end.min_distance, 1.05 * c);
  EXPECT_TRUE(penetrates(z, pose_at(last, id)));
  // The flange stops the ring at the fixed end.
  EXPECT_TRUE(
      penetrates(z, pose_at(Vector3d(0.5 * p["flange_thickness"].get<double>(), 0, 0), id)));
}

INSTANTIATE_TEST_SUITE_P(Puzzle, PuzzleWaypoints, testing::Values(0.01, 0.004, 0.03),
                         [](const testing::TestParamInfo<double>& info) {
                           return clearance_tag(info.param);
                         });

// ---------------------------------------------------------------------------------------------

TEST(PuzzleRegistry, TwistedSlotsWithoutAntechamber) {
  const Puzzle z = generate_puzzle("twisted_slots", {{"antechamber_length", 0.0}});
  MeshReport report;
  count_edge_defects(z.static_part, report);
  EXPECT_TRUE(report.watertight());
  EXPECT_EQ(report.misoriented_edges, 0u);
  EXPECT_NEAR(z.static_part.volume(), expected_volumes(z.type, z.parameters).static_mesh, 1e-12);
  const Contact contact = measure(z.static_part, z.moving_part, z.start);
  EXPECT_EQ(contact.inside, 0);
  EXPECT_NEAR(contact.min_distance, 0.01, 1e-9);
}

TEST(PuzzleMeshing, CellComplexRejectsEdgeAndVertexContacts) {
  using meshing::Box;
  const Box a{Vector3d(0, 0, 0), Vector3d(1, 1, 1)};
  EXPECT_THROW(meshing::cell_complex({a, Box{Vector3d(1, 1, 0), Vector3d(2, 2, 1)}}, {}),
               std::logic_error);
  EXPECT_THROW(meshing::cell_complex({a, Box{Vector3d(1, 1, 1), Vector3d(2, 2, 2)}}, {}),
               std::logic_error);
  // A cavity touching the outside along an edge is non-manifold too.
  EXPECT_THROW(meshing::cell_complex({Box{Vector3d(0, 0, 0), Vector3d(2, 2, 2)}},
                                     {Box{Vector3d(0, 0, 0), Vector3d(1, 1, 2)},
                                      Box{Vector3d(1, 1, 0), Vector3d(2, 2, 2)}}),
               std::logic_error);
  EXPECT_THROW(meshing::cell_complex({}, {}), std::logic_error);
  // Face-sharing boxes merge into one closed L-shaped solid.
  const Mesh l = meshing::cell_complex(
      {a, Box{Vector3d(1, 0, 0), Vector3d(2, 1, 1)}, Box{Vector3d(0, 1, 0), Vector3d(1, 2, 1)}},
      {});
  MeshReport report;
  count_edge_defects(l, report);
  EXPECT_TRUE(report.watertight());
  EXPECT_EQ(report.misoriented_edges, 0u);
  EXPECT_EQ(nonmanifold_vertices(l), 0);
  EXPECT_NEAR(l.volume(), 3.0, 1e-12);
}

TEST(PuzzleMeshing, TestHelpersAgreeOnASimpleBox) {
  // Guards the brute-force helpers the clearance tests rely on.
  const Mesh box = meshing::cell_complex({meshing::Box{Vector3d(0, 0, 0), Vector3d(1, 2, 3)}}, {});
  const Query q(box);
  EXPECT_TRUE(q.inside(Vector3d(0.5, 1, 1.5)));
  EXPECT_FALSE(q.inside(Vector3d(1.5, 1, 1.5)));
  EXPECT_FALSE(q.inside(Vector3d(-0.1, 1, 1.5)));
  EXPECT_NEAR(q.distance(Vector3d(0.5, 1, 3.25)), 0.25, 1e-12);
  EXPECT_NEAR(q.distance(Vector3d(0.9, 1, 1.5)), 0.1, 1e-12);
  EXPECT_NEAR(q.distance(Vector3d(2, 3, 4)), std::sqrt(3.0), 1e-12);
  EXPECT_EQ(nonmanifold_vertices(box), 0);
  // Two boxes sharing only a vertex (welded): one non-manifold vertex.
  Mesh two = box;
  const Mesh other =
      meshing::cell_complex({meshing::Box{Vector3d(1, 2, 3), Vector3d(2, 3, 4)}}, {});
  const int offset = static_cast<int>(two.vertices.size());
  int corner = -1;
  for (std::size_t i = 0; i < box.vertices.size(); ++i) {
    if (box.vertices[i] == Vector3d(1, 2, 3)) corner = static_cast<int>(i);
  }
  ASSERT_GE(corner, 0);
  std::vector<int> map;
  for (const auto& v : other.vertices) {
    map.push_back(v == Vector3d(1, 2, 3) ? corner : offset + static_cast<int>(map.size()));
    two.vertices.push_back(v);
  }
  for (const auto& t : other.triangles) two.triangles.emplace_back(map[t[0]], map[t[1]], map[t[2]]);
  EXPECT_EQ(nonmanifold_vertices(two), 1);
}

}  // namespace
}  // namespace cmg
