// Built-in puzzle registry: the types and their defaults, deterministic generation, parameter
// errors that name the key, and the scene files of scenes/ (geometry: test_puzzles.cpp).
#include <gtest/gtest.h>

#include <fstream>
#include <limits>
#include <string>

#include "models/error.h"
#include "models/puzzles.h"

namespace cmg {
namespace {

using json = nlohmann::json;

TEST(PuzzleRegistry, TypesDefaultsAndResolvedParameters) {
  const auto types = puzzle_types();
  ASSERT_EQ(types.size(), 3u);
  for (const auto& type : types) {
    const json d = puzzle_defaults(type);
    ASSERT_TRUE(d.is_object()) << type;
    EXPECT_DOUBLE_EQ(d.at("clearance").get<double>(), 0.01) << type;
    for (const auto& [k, v] : d.items()) EXPECT_TRUE(v.is_number()) << type << " " << k;
    const Puzzle z = generate_puzzle(type, json::object());
    EXPECT_EQ(z.type, type);
    EXPECT_EQ(z.parameters, d) << type;
    EXPECT_FALSE(z.description.empty());
    EXPECT_EQ(generate_puzzle(type, nullptr).parameters, d);  // null = all defaults
  }
  const Puzzle z = generate_puzzle("peg_in_hole", {{"clearance", 0.02}, {"peg_length", 1.0}});
  EXPECT_DOUBLE_EQ(z.parameters["clearance"].get<double>(), 0.02);
  EXPECT_DOUBLE_EQ(z.parameters["peg_length"].get<double>(), 1.0);
  EXPECT_DOUBLE_EQ(z.parameters["block_size"].get<double>(), 1.0);
}

TEST(PuzzleRegistry, GenerationIsDeterministic) {
  for (const auto& type : puzzle_types()) {
    const Puzzle a = generate_puzzle(type, {{"clearance", 0.007}});
    const Puzzle b = generate_puzzle(type, {{"clearance", 0.007}});
    for (auto [x, y] :
         {std::pair{&a.static_part, &b.static_part}, std::pair{&a.moving_part, &b.moving_part}}) {
      ASSERT_EQ(x->vertices.size(), y->vertices.size());
      ASSERT_EQ(x->triangles.size(), y->triangles.size());
      for (std::size_t i = 0; i < x->vertices.size(); ++i)
        EXPECT_EQ(x->vertices[i], y->vertices[i]);
      for (std::size_t i = 0; i < x->triangles.size(); ++i)
        EXPECT_EQ(x->triangles[i], y->triangles[i]);
    }
    EXPECT_EQ(a.start.position, b.start.position);
    EXPECT_EQ(a.goal.position, b.goal.position);
  }
}

// The error message must name the offending key.
void expect_error(const std::string& type, const json& parameters, const std::string& key) {
  try {
    generate_puzzle(type, parameters);
    ADD_FAILURE() << type << " accepted " << parameters.dump();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos)
        << type << " " << parameters.dump() << ": " << e.what();
  }
}

TEST(PuzzleRegistry, BadParametersNameTheKey) {
  for (const auto& type : puzzle_types()) {
    expect_error(type, {{"clearence", 0.01}}, "clearence");
    expect_error(type, {{"clearance", 0.0}}, "clearance");
    expect_error(type, {{"clearance", -0.01}}, "clearance");
    expect_error(type, {{"clearance", "0.01"}}, "clearance");
    expect_error(type, {{"clearance", true}}, "clearance");
    expect_error(type, {{"clearance", std::numeric_limits<double>::infinity()}}, "clearance");
    expect_error(type, json::array({1, 2}), type);
  }
  expect_error("corkscrew", json::object(), "corkscrew");
  EXPECT_THROW(puzzle_defaults("corkscrew"), InputError);
  // Parts that would not fit, or no puzzle left.
  expect_error("peg_in_hole", {{"peg_width", 1.0}}, "peg_width");
  expect_error("peg_in_hole", {{"hole_depth", 1.0}}, "hole_depth");
  expect_error("peg_in_hole", {{"block_size", -1.0}}, "block_size");
  expect_error("twisted_slots", {{"key_length", 1.2}}, "key_length");
  expect_error("twisted_slots", {{"key_length", 0.05}}, "key_length");
  expect_error("twisted_slots", {{"key_thickness", 0.5}}, "key_thickness");
  expect_error("twisted_slots", {{"key_width", 0.65}}, "key_width");
  expect_error("twisted_slots", {{"antechamber_length", 0.2}}, "antechamber_length");
  expect_error("twisted_slots", {{"antechamber_length", -0.1}}, "antechamber_length");
  expect_error("ring_on_rod", {{"bend_angle_deg", 200.0}}, "bend_angle_deg");
  expect_error("ring_on_rod", {{"bend_radius", 0.15}}, "bend_radius");
  expect_error("ring_on_rod", {{"flange_radius", 0.15}}, "flange_radius");
  expect_error("ring_on_rod", {{"start_gap", 0.005}}, "start_gap");
  expect_error("ring_on_rod", {{"first_length", 0.1}}, "first_length");
  expect_error("ring_on_rod", {{"rod_segments", 95.5}}, "rod_segments");
  expect_error("ring_on_rod", {{"tube_segments", 2}}, "tube_segments");
  // Tessellation too coarse for the clearance.
  expect_error("ring_on_rod", {{"rod_segments", 12}}, "rod_segments");
  expect_error("ring_on_rod", {{"clearance", 0.0002}}, "segments");
  // A dimension tiny against the rest: no solid, zero-area triangles or an inside-out torus,
  // which must be an InputError naming the key, not an internal error or an open mesh for plan.
  for (const auto& [type, key] :
       std::vector<std::pair<std::string, std::string>>{{"peg_in_hole", "peg_width"},
                                                        {"twisted_slots", "wall_thickness"},
                                                        {"ring_on_rod", "rod_radius"},
                                                        {"ring_on_rod", "ring_tube_radius"}})
    expect_error(type, {{key, 1e-20}}, "too small");
  // Tiny but sound, and a tiny clearance (zero-clearance puzzles are the point).
  EXPECT_NO_THROW(generate_puzzle("ring_on_rod", {{"rod_radius", 1e-9}}));
  EXPECT_NO_THROW(generate_puzzle("peg_in_hole", {{"clearance", 1e-20}}));
}

TEST(PuzzleScenes, SceneFilesUseTheLoaderLayoutAndGenerate) {
  for (const auto& type : puzzle_types()) {
    const std::string file = std::string(CMG_SOURCE_DIR) + "/scenes/" + type + ".json";
    std::ifstream in(file);
    ASSERT_TRUE(in) << file;
    const json j = json::parse(in);
    EXPECT_EQ(j.at("name"), type);
    EXPECT_TRUE(j.at("units").is_string());
    EXPECT_TRUE(j.at("description").is_string());
    EXPECT_EQ(j.at("puzzle").at("type"), type);
    const Puzzle z = generate_puzzle(type, j.at("puzzle").at("parameters"));
    EXPECT_FALSE(z.static_part.empty());
  }
}

}  // namespace
}  // namespace cmg
