#include "models/puzzles.h"

#include <cmath>
#include <functional>
#include <iomanip>
#include <map>
#include <numbers>
#include <sstream>

#include "models/error.h"
#include "models/puzzle_meshing.h"

// Geometry and parameter choices are documented in docs/puzzles.md. All three puzzles span about
// 2 units assembled, like the benchmark datasets, so clearances compare with the planner's
// allowance after normalisation to the unit sphere.
namespace cmg {

namespace {

using json = nlohmann::json;
using Eigen::Vector3d;
using meshing::Box;

constexpr double kPi = std::numbers::pi;
// Distance of the goal beyond the point where the parts separate.
constexpr double kGoalDistance = 2.0;

std::string number(double x) {
  std::ostringstream s;
  s << std::setprecision(10) << x;
  return s.str();
}

// Resolved parameters of one generator call: defaults overridden by the user's keys, each
// checked to be a known key and a finite number. Every failure names the key and its value.
class Params {
 public:
  Params(std::string type, const json& defaults, const json& given)
      : type_(std::move(type)), values_(defaults) {
    if (given.is_null()) return;
    if (!given.is_object()) {
      throw InputError("puzzle '" + type_ + "': parameters must be a JSON object, got " +
                       given.dump());
    }
    for (const auto& [key, value] : given.items()) {
      if (!defaults.contains(key)) {
        std::string known;
        for (const auto& [k, v] : defaults.items()) known += (known.empty() ? "" : ", ") + k;
        throw InputError("puzzle '" + type_ + "': unknown parameter '" + key +
                         "' (known: " + known + ")");
      }
      if (!value.is_number() || !std::isfinite(value.get<double>())) {
        throw InputError("puzzle '" + type_ + "': parameter '" + key + "' = " + value.dump() +
                         " must be a finite number");
      }
      values_[key] = value;
    }
  }

  double get(const std::string& key) const { return values_.at(key).get<double>(); }

  [[noreturn]] void fail(const std::string& key, const std::string& why) const {
    throw InputError("puzzle '" + type_ + "': parameter '" + key + "' = " + number(get(key)) +
                     ": " + why);
  }

  double positive(const std::string& key) const {
    const double v = get(key);
    if (!(v > 0.0)) fail(key, "must be > 0");
    return v;
  }

  double non_negative(const std::string& key) const {
    const double v = get(key);
    if (v < 0.0) fail(key, "must be >= 0");
    return v;
  }

  int count(const std::string& key, int min, int max) {
    const double v = get(key);
    if (v != std::floor(v) || v < min || v > max) {
      fail(key, "must be an integer in [" + std::to_string(min) + ", " + std::to_string(max) + "]");
    }
    values_[key] = static_cast<int>(v);  // resolved parameters show counts as integers
    return static_cast<int>(v);
  }

  const json& resolved() const { return values_; }

 private:
  std::string type_;
  json values_;
};

json peg_in_hole_defaults() {
  return {{"block_size", 1.0}, {"block_height", 1.0}, {"hole_depth", 0.8},
          {"peg_width", 0.4},  {"peg_length", 1.2},   {"clearance", 0.01}};
}

// Block [-B/2, B/2]^2 x [0, H] with a blind square hole of side peg_width + 2 clearance from the
// top down to H - hole_depth; the peg (mesh frame at its centre) rests clearance above the
// bottom, centred, so every side face and the bottom are exactly clearance away.
Puzzle peg_in_hole(const json& parameters) {
  Params p("peg_in_hole", peg_in_hole_defaults(), parameters);
  const double block = p.positive("block_size"), height = p.positive("block_height");
  const double depth = p.positive("hole_depth"), width = p.positive("peg_width");
  const double length = p.positive("peg_length"), c = p.positive("clearance");
  const double half_hole = 0.5 * width + c;
  if (!(2.0 * half_hole < block)) {
    p.fail("peg_width", "peg_width + 2 * clearance = " + number(2.0 * half_hole) +
                            " must be < block_size = " + number(block) + " (the hole needs walls)");
  }
  if (!(depth < height)) {
    p.fail("hole_depth", "must be < block_height = " + number(height) + " (a blind hole)");
  }
  if (!(depth > c)) p.fail("hole_depth", "must be > clearance = " + number(c));

  Puzzle z;
  z.type = "peg_in_hole";
  z.parameters = p.resolved();
  z.static_part = meshing::cell_complex(
      {Box{Vector3d(-0.5 * block, -0.5 * block, 0.0), Vector3d(0.5 * block, 0.5 * block, height)}},
      {Box{Vector3d(-half_hole, -half_hole, height - depth),
           Vector3d(half_hole, half_hole, height)}});
  z.moving_part = meshing::cell_complex({Box{Vector3d(-0.5 * width, -0.5 * width, -0.5 * length),
                                             Vector3d(0.5 * width, 0.5 * width, 0.5 * length)}},
                                        {});
  z.start.position = Vector3d(0.0, 0.0, height - depth + c + 0.5 * length);
  z.goal.position = Vector3d(0.0, 0.0, height + 0.5 * length + kGoalDistance);
  z.description = "Pull the square peg straight out of the blind square hole along +z (clearance " +
                  number(c) + " on the sides and bottom; the square section blocks rotation).";
  return z;
}

json twisted_slots_defaults() {
  return {{"key_length", 0.8},      {"key_width", 0.4},           {"key_thickness", 0.1},
          {"wall_thickness", 0.08}, {"chamber_length", 1.0},      {"chamber_width", 0.66},
          {"chamber_height", 0.66}, {"antechamber_length", 0.45}, {"clearance", 0.01}};
}

// Chamber interior [-L/2, L/2] x [-W/2, W/2] x [-H/2, H/2] with walls of thickness t. Slot 1
// (in the -x wall) is (key_width + 2c) along y by (key_thickness + 2c) along z; slot 2 (in the
// +x wall) is the same turned 90 degrees about x. The key (mesh frame at its centre, length
// along x, width along y) starts threaded halfway through slot 1.
//
// Behind slot 1 there is a closed antechamber (same section as the chamber): without it the key
// could simply be pulled back out of slot 1 and carried around the box to the goal, and the
// push-turn-push solution would not be needed. antechamber_length = 0 removes it.
Puzzle twisted_slots(const json& parameters) {
  Params p("twisted_slots", twisted_slots_defaults(), parameters);
  const double kl = p.positive("key_length"), kw = p.positive("key_width");
  const double kt = p.positive("key_thickness"), t = p.positive("wall_thickness");
  const double cl = p.positive("chamber_length"), cw = p.positive("chamber_width");
  const double ch = p.positive("chamber_height"), ante = p.non_negative("antechamber_length");
  const double c = p.positive("clearance");
  if (!(kt < kw)) {
    p.fail("key_thickness", "must be < key_width = " + number(kw) + " (a flat key)");
  }
  if (!(kl < cl)) {
    p.fail("key_length", "must be < chamber_length = " + number(cl) +
                             " (the key must fit inside the chamber to turn)");
  }
  if (!(kl > t)) {
    p.fail("key_length", "must be > wall_thickness = " + number(t) +
                             " (threaded halfway, the key reaches out of both sides of slot 1)");
  }
  const double slot_long = kw + 2.0 * c, slot_short = kt + 2.0 * c;
  if (!(slot_long < cw) || !(slot_long < ch)) {
    p.fail("key_width", "key_width + 2 * clearance = " + number(slot_long) +
                            " must be < chamber_width = " + number(cw) +
                            " and < chamber_height = " + number(ch) +
                            " (the slots must lie inside the chamber walls)");
  }
  const double diagonal = std::hypot(kw, kt);
  if (!(diagonal < std::min(cw, ch))) {
    p.fail("key_width", "the key section diagonal " + number(diagonal) +
                            " must be < chamber_width and chamber_height (room to turn)");
  }
  const double protrusion = 0.5 * (kl - t);  // key length outside slot 1 on each side at start
  if (ante > 0.0 && !(ante > protrusion)) {
    p.fail("antechamber_length", "must be 0 (none) or > (key_length - wall_thickness) / 2 = " +
                                     number(protrusion) + " (room for the key's outer half)");
  }

  const double x_in = 0.5 * cl;    // inner faces of the slotted walls at -x_in, +x_in
  const double x_ante = x_in + t;  // antechamber starts behind wall 1
  const double x_back = ante > 0.0 ? x_ante + ante + t : x_in + t;  // outer -x face
  const double y_out = 0.5 * cw + t, z_out = 0.5 * ch + t;
  std::vector<Box> holes = {
      Box{Vector3d(-x_in, -0.5 * cw, -0.5 * ch), Vector3d(x_in, 0.5 * cw, 0.5 * ch)},
      Box{Vector3d(-x_ante, -0.5 * slot_long, -0.5 * slot_short),
          Vector3d(-x_in, 0.5 * slot_long, 0.5 * slot_short)},
      Box{Vector3d(x_in, -0.5 * slot_short, -0.5 * slot_long),
          Vector3d(x_in + t, 0.5 * slot_short, 0.5 * slot_long)}};
  if (ante > 0.0) {
    holes.push_back(
        Box{Vector3d(-x_ante - ante, -0.5 * cw, -0.5 * ch), Vector3d(-x_ante, 0.5 * cw, 0.5 * ch)});
  }

  Puzzle z;
  z.type = "twisted_slots";
  z.parameters = p.resolved();
  z.static_part = meshing::cell_complex(
      {Box{Vector3d(-x_back, -y_out, -z_out), Vector3d(x_in + t, y_out, z_out)}}, holes);
  z.moving_part = meshing::cell_complex(
      {Box{Vector3d(-0.5 * kl, -0.5 * kw, -0.5 * kt), Vector3d(0.5 * kl, 0.5 * kw, 0.5 * kt)}}, {});
  z.start.position = Vector3d(-x_in - 0.5 * t, 0.0, 0.0);
  z.goal.position = Vector3d(x_in + t + 0.5 * kl + kGoalDistance, 0.0, 0.0);
  z.description =
      "Push the flat key through slot 1 into the chamber, turn it 90 degrees about "
      "its long axis (+x), push it out through slot 2 (clearance " +
      number(c) + ").";
  return z;
}

json ring_on_rod_defaults() {
  return {{"rod_radius", 0.1},        {"bend_radius", 0.5},       {"bend_angle_deg", 100.0},
          {"first_length", 0.8},      {"second_length", 0.6},     {"flange_radius", 0.3},
          {"flange_thickness", 0.05}, {"ring_tube_radius", 0.04}, {"start_gap", 0.05},
          {"clearance", 0.01},        {"rod_segments", 96},       {"arc_segments", 48},
          {"ring_segments", 96},      {"tube_segments", 32}};
}

// Rod centreline in the xy plane: from the origin along +x for first_length (the flange is its
// first flange_thickness), then an arc of bend_radius turning towards +y by bend_angle_deg, then
// straight for second_length to the capped free end. The ring (torus, axis along its local x,
// mesh frame at its centre) has hole radius rod_radius + clearance and starts start_gap in
// front of the flange with identity orientation (rod tangent there is +x).
Puzzle ring_on_rod(const json& parameters) {
  Params p("ring_on_rod", ring_on_rod_defaults(), parameters);
  const double r = p.positive("rod_radius"), rb = p.positive("bend_radius");
  const double angle_deg = p.positive("bend_angle_deg");
  const double l1 = p.positive("first_length"), l2 = p.positive("second_length");
  const double fr = p.positive("flange_radius"), ft = p.positive("flange_thickness");
  const double a = p.positive("ring_tube_radius"), gap = p.positive("start_gap");
  const double c = p.positive("clearance");
  const int n_rod = p.count("rod_segments", 8, 2048), n_arc = p.count("arc_segments", 1, 4096);
  const int n_ring = p.count("ring_segments", 8, 2048), n_tube = p.count("tube_segments", 4, 1024);
  if (angle_deg > 180.0) p.fail("bend_angle_deg", "must be <= 180 (the rod must not curl back)");
  const double major = r + c + a;  // tube centre circle: hole radius is exactly r + c
  const double outer = major + a;
  if (!(outer < rb)) {
    p.fail("bend_radius",
           "must be > ring outer radius rod_radius + clearance + "
           "2 * ring_tube_radius = " +
               number(outer) + " (the ring must follow the bend)");
  }
  if (!(fr > outer)) {
    p.fail("flange_radius",
           "must be > ring outer radius " + number(outer) + " (the flange must stop the ring)");
  }
  if (gap < c) p.fail("start_gap", "must be >= clearance = " + number(c));
  if (!(l1 > ft + gap + 2.0 * a)) {
    p.fail("first_length", "must be > flange_thickness + start_gap + 2 * ring_tube_radius = " +
                               number(ft + gap + 2.0 * a) + " (the ring starts on it)");
  }
  const double theta = angle_deg * kPi / 180.0;
  // Polygonal approximation errors must stay well below the clearance.
  const double limit = 0.2 * c;
  const auto check = [&](const std::string& key, double error, const std::string& what) {
    if (!(error < limit)) {
      p.fail(key, "polygon error " + number(error) + " of the " + what +
                      " must be < clearance / 5 = " + number(limit) + "; raise " + key);
    }
  };
  check("rod_segments", meshing::sagitta(r, 2.0 * kPi / n_rod), "rod section");
  check("arc_segments", meshing::sagitta(rb + r, theta / n_arc), "bend");
  check("ring_segments", meshing::sagitta(outer, 2.0 * kPi / n_ring), "ring");
  check("tube_segments", meshing::sagitta(a, 2.0 * kPi / n_tube), "ring tube");

  // Planar curve: binormal +z is constant, so (left normal u, z, tangent) is rotation-minimizing.
  const Vector3d ez = Vector3d::UnitZ();
  const auto section = [&](const Vector3d& center, double alpha, double radius) {
    return meshing::SweepSection{center, Vector3d(-std::sin(alpha), std::cos(alpha), 0.0), ez,
                                 radius};
  };
  std::vector<meshing::SweepSection> sections;
  sections.push_back(section(Vector3d::Zero(), 0.0, fr));
  sections.push_back(section(Vector3d(ft, 0.0, 0.0), 0.0, fr));
  sections.push_back(section(Vector3d(ft, 0.0, 0.0), 0.0, r));  // flange face: flat annulus
  const Vector3d bend_center(l1, rb, 0.0);
  const auto arc_point = [&](double alpha) {
    return Vector3d(bend_center + rb * Vector3d(std::sin(alpha), -std::cos(alpha), 0.0));
  };
  for (int i = 0; i <= n_arc; ++i) {
    const double alpha = theta * i / n_arc;
    sections.push_back(section(arc_point(alpha), alpha, r));
  }
  const Vector3d end_tangent(std::cos(theta), std::sin(theta), 0.0);
  const Vector3d end = arc_point(theta) + l2 * end_tangent;
  sections.push_back(section(end, theta, r));

  Puzzle z;
  z.type = "ring_on_rod";
  z.parameters = p.resolved();
  z.static_part = meshing::sweep(sections, n_rod);
  z.moving_part = meshing::torus(major, a, n_ring, n_tube);
  z.start.position = Vector3d(ft + gap + a, 0.0, 0.0);
  z.goal.position = end + kGoalDistance * end_tangent;
  z.description = "Slide the ring along the bent rod and off its free end, turning it " +
                  number(angle_deg) +
                  " degrees about z through the bend to keep it "
                  "perpendicular to the rod (clearance " +
                  number(c) + ").";
  return z;
}

using Generator = std::function<Puzzle(const json&)>;
struct Entry {
  std::function<json()> defaults;
  Generator generate;
};

const std::map<std::string, Entry>& registry() {
  static const std::map<std::string, Entry> r = {
      {"peg_in_hole", {peg_in_hole_defaults, peg_in_hole}},
      {"twisted_slots", {twisted_slots_defaults, twisted_slots}},
      {"ring_on_rod", {ring_on_rod_defaults, ring_on_rod}}};
  return r;
}

const Entry& lookup(const std::string& type) {
  const auto it = registry().find(type);
  if (it == registry().end()) {
    std::string known;
    for (const auto& name : puzzle_types()) known += (known.empty() ? "" : ", ") + name;
    throw InputError("unknown puzzle type '" + type + "' (known: " + known + ")");
  }
  return it->second;
}

}  // namespace

std::vector<std::string> puzzle_types() {
  return {"peg_in_hole", "twisted_slots", "ring_on_rod"};
}

json puzzle_defaults(const std::string& type) {
  return lookup(type).defaults();
}

Puzzle generate_puzzle(const std::string& type, const json& parameters) {
  const Entry& entry = lookup(type);
  // Each generator checks how its parameters relate; a dimension tiny against the rest still
  // passes those and gives a part with zero-area triangles or no solid at all (peg_width 1e-20:
  // "cell_complex: the solid is empty", ring_tube_radius 1e-20: an inside-out torus, rod_radius
  // 1e-20: 4,992 zero-area triangles). That is the user's input, not a builder mistake.
  auto degenerate = [&](const std::string& what) {
    return InputError("puzzle '" + type + "': " + what +
                      ": a dimension is too small against the others (parameters " +
                      Params(type, entry.defaults(), parameters).resolved().dump() + ")");
  };
  Puzzle puzzle;
  try {
    puzzle = entry.generate(parameters);
  } catch (const std::logic_error& e) {
    throw degenerate(std::string("the parts could not be built (") + e.what() + ")");
  }
  for (const auto& [name, mesh] :
       {std::pair<const char*, const Mesh&>{"static", puzzle.static_part},
        {"moving", puzzle.moving_part}}) {
    MeshReport report;
    clean_mesh(mesh, report);
    if (report.degenerate_triangles > 0 || !report.watertight())
      throw degenerate(std::string("the ") + name + " part comes out degenerate (" +
                       std::to_string(report.degenerate_triangles) + " of " +
                       std::to_string(mesh.triangles.size()) + " triangles of zero area, " +
                       std::to_string(report.open_edges) + " open edges)");
    // Construction guarantees the orientation of a sound mesh; this guards against a future
    // builder mistake.
    if (!(meshing::signed_volume(mesh) > 0.0))
      throw std::logic_error("generate_puzzle(" + type + "): the " + name + " mesh is inside out");
  }
  return puzzle;
}

}  // namespace cmg
