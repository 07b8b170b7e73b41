// Contact-aware extension (sliding, retraction, section search, deep margin, reverse contacts) and
// certified edges, on analytic scenes: a slab, an edge, a slot.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <string>

#include "models/surface_sampler.h"
#include "planner/geometry/metric.h"
#include "planner/search/contact_extender.h"
#include "planner/search/rrt_planner.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

// A static mesh (96^3 or the given resolution, padding 0.2) and a moving cube 0.1 wide with
// 2000 surface samples.
struct CubeFixture {
  std::shared_ptr<const SdfGrid> grid;
  std::unique_ptr<ClearanceOracle> oracle;
  explicit CubeFixture(const Mesh& obstacles, int resolution = 96) {
    SdfGridConfig c;
    c.resolution = resolution;
    c.padding = 0.2;
    grid = std::make_shared<const SdfGrid>(SdfGrid::build(obstacles, c));
    const Mesh part = test::box_mesh({-0.05, -0.05, -0.05}, {0.05, 0.05, 0.05});
    oracle = std::make_unique<ClearanceOracle>(grid, sample_surface(part, 2000, 5).points);
  }
};

// A large static slab with its top face at z = 0.
struct SlabFixture : CubeFixture {
  SlabFixture() : CubeFixture(test::box_mesh({-0.8, -0.8, -0.4}, {0.8, 0.8, 0.0})) {}
};

// The extension variants every sliding test runs: (retraction, step halvings, clustering).
std::vector<ExtendConfig> extension_variants() {
  std::vector<ExtendConfig> v(6);  // v[0]: the default, Gauss-Newton then Adam
  v[5].retraction = ExtendConfig::Retraction::kGaussNewton;
  v[1].retraction = ExtendConfig::Retraction::kProjection;
  v[2].retraction = ExtendConfig::Retraction::kProjection;
  v[2].step_halvings = 3;
  v[3].retraction = ExtendConfig::Retraction::kAdam;
  // TR-RRT's K-means clusters and Adam retraction with our tangent cone. (With TR-RRT's
  // equality projection as well it slides along the plane but stops at the edge: see
  // SlidesAroundAnEdge.)
  v[4].retraction = ExtendConfig::Retraction::kAdam;
  v[4].clustering = ContactClustering::kKMeans;
  return v;
}

std::string describe(const ExtendConfig& ec) {
  return std::string(to_string(ec.retraction)) + " halvings " + std::to_string(ec.step_halvings) +
         " " + to_string(ec.clustering) + (ec.tangent_cone ? " cone" : " equality");
}

// One extension from `from` to `target` on the slab, steps of 0.01.
std::vector<Config> slide(const StateValidity& sv, ExtendConfig ec, int max_steps,
                          const Config& from, const Config& target, ExtendStats& stats) {
  ec.eta = 0.01;
  ec.max_steps = max_steps;
  std::vector<Config> chain;
  ExtendWorkspace ws;
  ContactExtender(sv, ec).extend(from, target, chain, ws, stats);
  return chain;
}

TEST(ContactExtender, SlidesAlongAPlaneWithoutPenetrating) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  // Resting on the slab (bottom face at z = 0), aiming down-and-sideways into the slab.
  Config from = Config::Zero();
  from[2] = 0.05;
  Config target = from;
  target[0] = 0.4;
  target[2] = -0.3;
  for (const ExtendConfig& ec : extension_variants()) {
    SCOPED_TRACE(describe(ec));
    ExtendStats stats;
    const std::vector<Config> chain = slide(sv, ec, 60, from, target, stats);
    ASSERT_GT(chain.size(), 10u);
    EXPECT_GT(stats.contact_steps, 5u);
    // It slid sideways, stayed in contact and never penetrated beyond delta.
    EXPECT_GT(chain.back()[0], 0.2);
    for (const auto& q : chain) {
      const double c = sv.clearance(q);
      EXPECT_GT(c, -sv.delta()) << q.transpose();
      EXPECT_LT(c, 0.02) << "lost contact at " << q.transpose();
    }
    // A plain straight extension stops at the plane instead.
    ExtendConfig straight = ec;
    straight.contact_aware = false;
    const std::vector<Config> chain2 = slide(sv, straight, 60, from, target, stats);
    EXPECT_LT(chain2.empty() ? 0.0 : chain2.back()[0], 0.05);
  }
}

// Gauss-Newton aims the penetrating samples at retract_target x delta. Against the flat slab the
// distance is linear in the translation, so one step lifts the cube's bottom face to about that
// clearance: slightly short (measured 0.06 delta at every target), most likely because the
// side-face samples just above the bottom edge penetrate less and share the least-squares fit.
// The targets are at least 0.25 delta apart.
TEST(ContactExtender, RetractionLandsAtTheTarget) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  for (const double aim : {0.25, 0.0, 0.6}) {
    SCOPED_TRACE(aim);
    ExtendConfig ec;
    ec.node_margin = 0.5;  // the pose below is 0.8 delta deep: it must be retracted
    ec.retract_target = aim;
    const ContactExtender extender(sv, ec);
    Config q = Config::Zero();
    q[0] = 0.1;
    q[2] = 0.05 - 0.8 * sv.delta();  // bottom face 0.8 delta into the slab
    ASSERT_LT(sv.clearance(q), -0.7 * sv.delta());
    ExtendWorkspace ws;
    ExtendStats stats;
    ASSERT_TRUE(extender.retract(q, ws, stats));
    EXPECT_EQ(stats.retractions, 1u);
    EXPECT_NEAR(sv.clearance(q), aim * sv.delta(), 0.1 * sv.delta());
  }
}

TEST(ContactExtender, SlidesAroundAnEdge) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  // Along the top face toward and over the edge at x = 0.8, target below the slab's side.
  Config from = Config::Zero();
  from[0] = 0.6;
  from[2] = 0.05;
  Config target = from;
  target[0] = 0.9;
  target[2] = -0.3;
  for (const ExtendConfig& ec : extension_variants()) {
    SCOPED_TRACE(describe(ec));
    ExtendStats stats;
    const std::vector<Config> chain = slide(sv, ec, 200, from, target, stats);
    ASSERT_FALSE(chain.empty());
    for (const auto& q : chain) EXPECT_GT(sv.clearance(q), -sv.delta());
    EXPECT_GT(chain.back()[0], 0.84);   // went past the edge
    EXPECT_LT(chain.back()[2], -0.05);  // and down the side
  }
  // The tangent cone is what takes it round. With TR-RRT's equality projection (either
  // clustering) the slide stops where the cube's front reaches the edge (measured x = 0.74-0.75).
  // Our reading: the edge's contact rows lean forward, so projecting onto the tangent space of
  // every contact removes the forward motion too; the cone keeps it (moving on does not push in).
  for (const ContactClustering clustering :
       {ContactClustering::kGreedy, ContactClustering::kKMeans}) {
    ExtendConfig ec;
    ec.retraction = ExtendConfig::Retraction::kAdam;
    ec.clustering = clustering;
    ec.tangent_cone = false;
    SCOPED_TRACE(describe(ec));
    ExtendStats stats;
    const std::vector<Config> chain = slide(sv, ec, 200, from, target, stats);
    ASSERT_FALSE(chain.empty());
    for (const auto& q : chain) EXPECT_GT(sv.clearance(q), -sv.delta());
    EXPECT_LT(chain.back()[0], 0.8);
    EXPECT_GT(chain.back()[2], 0.0);
  }
}

// A cube 0.1 wide between a wall (its whole -y face touches) and a rib 0.03 wide (under a
// third of the +y face touches): centred, each side penetrates 0.0035.
struct RibSlotFixture : CubeFixture {
  RibSlotFixture()
      : CubeFixture(test::merged_mesh(test::box_mesh({-0.3, -0.3, -0.3}, {0.3, -0.0465, 0.3}),
                                      test::box_mesh({-0.015, 0.0465, -0.3}, {0.015, 0.3, 0.3})),
                    128) {}
  /// 0.002 off centre toward the rib: below -0.98 delta, where Gauss-Newton fails.
  static Config off_centre() {
    Config q = Config::Zero();
    q[1] = 0.002;
    return q;
  }
};

TEST(ContactExtender, ProjectionHoldsASlotWhereLeastSquaresIsOutvoted) {
  // From 0.002 off centre toward the rib, least squares weighs the ~3x more wall samples and
  // settles deep in the rib; the projection satisfies every linearized contact and lands inside the
  // 0.98 delta margin.
  const RibSlotFixture f;
  const StateValidity sv(*f.oracle);
  const Config off = RibSlotFixture::off_centre();
  ASSERT_LT(sv.clearance(off), -0.98 * sv.delta());
  ExtendConfig ec;
  ec.retraction = ExtendConfig::Retraction::kGaussNewton;
  ec.node_margin = 0.98;
  ExtendWorkspace ws;
  ExtendStats stats;
  Config q = off;
  EXPECT_FALSE(ContactExtender(sv, ec).retract(q, ws, stats)) << q.transpose();
  ec.retraction = ExtendConfig::Retraction::kProjection;
  q = off;
  ASSERT_TRUE(ContactExtender(sv, ec).retract(q, ws, stats));
  EXPECT_GT(sv.clearance(q), -0.98 * sv.delta()) << q.transpose();
  EXPECT_LT((q - off).norm(), 0.01);  // a small correction, not a jump
}

TEST(ContactExtender, GaussNewtonFallsBackToAdamWhereLeastSquaresIsOutvoted) {
  // The default retraction: where Gauss-Newton is outvoted (it ends 1.33 delta deep, 0.08 away),
  // Adam from the stepped pose pulls every contact toward the surface and lands inside the
  // margin; the result is Adam's own.
  const RibSlotFixture f;
  const StateValidity sv(*f.oracle);
  const Config off = RibSlotFixture::off_centre();
  auto retract = [&](ExtendConfig::Retraction r, Config& q) {
    ExtendConfig ec;
    ec.retraction = r;
    ec.node_margin = 0.98;
    ExtendWorkspace ws;
    ExtendStats stats;
    q = off;
    const bool ok = ContactExtender(sv, ec).retract(q, ws, stats);
    EXPECT_EQ(stats.retractions, 1u);
    EXPECT_EQ(stats.adam_rescues, r == ExtendConfig::Retraction::kGaussNewtonAdam ? 1u : 0u);
    return ok;
  };
  Config gn, adam, both;
  EXPECT_FALSE(retract(ExtendConfig::Retraction::kGaussNewton, gn));
  ASSERT_TRUE(retract(ExtendConfig::Retraction::kAdam, adam));
  ASSERT_TRUE(retract(ExtendConfig::Retraction::kGaussNewtonAdam, both));
  EXPECT_EQ(ExtendConfig{}.retraction, ExtendConfig::Retraction::kGaussNewtonAdam);
  EXPECT_GT(sv.clearance(both), -0.98 * sv.delta()) << both.transpose();
  EXPECT_LT((both - off).norm(), 0.02);
  EXPECT_EQ(both, adam);
}

TEST(ContactExtender, SectionSearchRescuesAFailedRetractionAcrossTheStep) {
  // The slot of ProjectionHoldsASlotWhereLeastSquaresIsOutvoted, where Gauss-Newton fails: the
  // compass search over the cross-section orthogonal to the step (+x, along the slot) finds the
  // centred pose, without moving along the step.
  const RibSlotFixture f;
  const StateValidity sv(*f.oracle);
  const Config off = RibSlotFixture::off_centre();
  ExtendConfig ec;
  ec.retraction = ExtendConfig::Retraction::kGaussNewton;
  ec.node_margin = 0.98;
  ec.section_search = 300;
  const ContactExtender extender(sv, ec);
  ExtendWorkspace ws;
  ExtendStats stats;
  Config q = off;
  EXPECT_FALSE(extender.retract(q, ws, stats));  // no step direction: no search
  EXPECT_EQ(stats.section_searches, 0u);
  Config step = Config::Zero();
  step[0] = 1.0;
  q = off;
  ASSERT_TRUE(extender.retract(q, ws, stats, &step)) << q.transpose();
  EXPECT_EQ(stats.section_searches, 1u);
  EXPECT_EQ(stats.section_rescues, 1u);
  EXPECT_GT(sv.clearance(q), -0.98 * sv.delta()) << q.transpose();
  EXPECT_LT(std::abs(q[0] - off[0]), 1e-3);  // did not undo (or overshoot) the step
  EXPECT_LT((q - off).norm(), 0.01);
  // The contacts it leaves are those of the final pose (the next step projects against them).
  for (const Contact& c : ws.contacts) EXPECT_GT(c.distance, -0.98 * sv.delta());
  // A step across the slot (+y) leaves no room: centring would move along the step.
  step = Config::Zero();
  step[1] = 1.0;
  q = off;
  EXPECT_FALSE(extender.retract(q, ws, stats, &step)) << q.transpose();
  EXPECT_EQ(stats.section_searches, 2u);
  EXPECT_EQ(stats.section_rescues, 1u);
}

TEST(ContactExtender, DeepMarginOpensASlotNarrowerThanTheNodeMargin) {
  // A cube 0.1 wide in a slot 0.093 wide: centred, each side penetrates 0.0035 = 0.7 delta,
  // deeper than the default node margin (0.5 delta) allows, shallower than -delta.
  const Mesh walls = test::merged_mesh(test::box_mesh({-0.8, -0.4, -0.4}, {0.8, -0.0465, 0.4}),
                                       test::box_mesh({-0.8, 0.0465, -0.4}, {0.8, 0.4, 0.4}));
  const CubeFixture f(walls);
  const StateValidity sv(*f.oracle);
  const Config from = Config::Zero();
  ASSERT_NEAR(sv.clearance(from), -0.0035, 3e-4);
  Config target = from;
  target[0] = 0.4;
  ExtendConfig ec;
  ec.max_steps = 60;
  ec.node_margin = 0.5;
  ec.section_search = 0;
  std::vector<Config> chain;
  ExtendWorkspace ws;
  ExtendStats stats;
  ContactExtender(sv, ec).extend(from, target, chain, ws, stats);
  EXPECT_LT(chain.empty() ? 0.0 : chain.back()[0], 0.02);  // no node clears -0.5 delta
  EXPECT_GT(stats.retraction_failures, 0u);
  ec.deep_margin = 0.98;
  ExtendStats deep;
  chain.clear();
  ContactExtender(sv, ec).extend(from, target, chain, ws, deep);
  ASSERT_FALSE(chain.empty());
  EXPECT_GT(chain.back()[0], 0.39);  // slid the whole way
  EXPECT_GT(deep.deep_nodes, 30u);
  for (const auto& q : chain) EXPECT_GT(sv.clearance(q), -0.98 * sv.delta()) << q.transpose();
}

TEST(ContactExtender, ReverseContactsSlideOverAKnifeEdgeTheForwardSamplesMiss) {
  // A long plate resting on a short knife edge 0.01 wide (top at z = 0). The plate's own samples
  // sit at |y| >= 0.04, so none is ever above the edge: only the edge's samples inside the plate
  // (reverse direction) see the contact. Aiming down-and-sideways, the extension needs their
  // rows to slide; without them the first step fails its (two-sided) check and the retraction
  // has nothing to pull on. The edge stays under the plate's flat bottom all the way.
  const Mesh knife = test::box_mesh({-0.02, -0.005, -0.4}, {0.02, 0.005, 0.0});
  const Mesh plate = test::box_mesh({-0.4, -0.15, -0.05}, {0.4, 0.15, 0.05});
  SdfGridConfig c;
  c.resolution = 128;
  c.padding = 0.2;
  const auto knife_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(knife, c));
  const auto plate_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(plate, c));
  std::vector<Eigen::Vector3f> plate_points;
  for (int i = -19; i <= 19; ++i)
    for (float y : {-0.14f, -0.1f, -0.07f, -0.04f, 0.04f, 0.07f, 0.1f, 0.14f})
      for (float z : {-0.05f, 0.05f}) plate_points.emplace_back(0.02f * i, y, z);
  const ClearanceOracle oracle(knife_sdf, plate_points, OracleConfig{}, plate_sdf,
                               sample_surface(knife, 20000, 9).points);
  const StateValidity sv(oracle);
  Config from = Config::Zero();
  from[2] = 0.051;  // the plate's bottom face just above the edge
  ASSERT_GT(sv.clearance(from), 0.0);
  Config target = from;
  target[0] = 0.3;
  target[2] = -0.3;
  ExtendConfig ec;
  ec.max_steps = 80;
  ec.section_search = 0;  // no derivative-free fallback: the rows alone must do it
  ec.reverse_contacts = false;
  std::vector<Config> chain;
  ExtendWorkspace ws;
  ExtendStats blind;
  ContactExtender(sv, ec).extend(from, target, chain, ws, blind);
  EXPECT_LT(chain.empty() ? 0.0 : chain.back()[0], 0.05);
  ec.reverse_contacts = true;
  ExtendStats seeing;
  chain.clear();
  ContactExtender(sv, ec).extend(from, target, chain, ws, seeing);
  ASSERT_FALSE(chain.empty());
  EXPECT_GT(chain.back()[0], 0.25) << chain.size() << " nodes, last " << chain.back().transpose();
  EXPECT_GT(seeing.contact_steps, 10u);
  for (const auto& q : chain) {
    EXPECT_GT(sv.clearance(q), -ec.node_margin * sv.delta()) << q.transpose();
    EXPECT_LT(sv.clearance(q), 0.02) << "lost contact at " << q.transpose();
  }
}

TEST(StateValidity, CertifiedEdgesNeverCrossTheSlab) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  std::mt19937_64 rng(9);
  int accepted = 0;
  for (int n = 0; n < 300; ++n) {
    Config a = Config::Zero(), b = Config::Zero();
    a[0] = uniform01(rng) - 0.5;
    b[0] = uniform01(rng) - 0.5;
    a[2] = 0.06 + 0.1 * uniform01(rng);
    b[2] = 0.06 + 0.1 * uniform01(rng);
    for (int i = 3; i < 6; ++i) {
      a[i] = uniform01(rng) - 0.5;
      b[i] = uniform01(rng) - 0.5;
    }
    if (!sv.valid(a) || !sv.valid(b)) continue;
    if (!sv.edge_valid(a, b)) continue;
    ++accepted;
    for (int s = 0; s <= 200; ++s)
      EXPECT_GT(sv.clearance(interpolate(a, b, s / 200.0)), -sv.delta());
  }
  EXPECT_GT(accepted, 30);
  // Through the slab: rejected.
  Config a = Config::Zero(), b = Config::Zero();
  a[2] = 0.2;
  b[2] = -0.6;
  EXPECT_FALSE(sv.edge_valid(a, b));
}

// An extension certifies its steps in a chain, each edge starting where the last one ended; the
// oracle then reads the cluster values at the shared end instead of evaluating them again. The
// answers must be those of edges certified on their own (an unrelated edge in between empties the
// reuse), near contact where some edges fail and some pass.
TEST(StateValidity, ChainedEdgesReuseEndValuesWithTheSameAnswers) {
  const SlabFixture f;
  const StateValidity sv(*f.oracle);
  std::mt19937_64 rng(17);
  std::vector<Config> chain(1, Config::Zero());
  chain[0][2] = 0.05;
  for (int k = 0; k < 400; ++k) {
    Config q = chain.back();
    q[0] += 0.004 * (uniform01(rng) - 0.3);
    q[1] += 0.004 * (uniform01(rng) - 0.5);
    q[2] = 0.05 + sv.delta() * (2.4 * uniform01(rng) - 0.8);  // from 0.8 delta deep to 1.6 above
    for (int i = 3; i < 6; ++i) q[i] += 0.01 * (uniform01(rng) - 0.5);
    chain.push_back(q);
  }
  Config far_a = Config::Zero(), far_b = Config::Zero();
  far_a[2] = far_b[2] = 0.5;
  far_b[0] = 0.01;
  std::vector<char> chained, alone;
  OracleCounters chained_work, alone_work;
  auto certify = [&](const Config& a, const Config& b, OracleCounters& work) {
    const OracleCounters before = oracle_counters();
    const bool ok = sv.edge_valid(a, b);
    work.points += oracle_counters().points - before.points;
    work.reused_points += oracle_counters().reused_points - before.reused_points;
    return ok;
  };
  for (std::size_t k = 0; k + 1 < chain.size(); ++k)
    chained.push_back(certify(chain[k], chain[k + 1], chained_work));
  for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
    ASSERT_TRUE(sv.edge_valid(far_a, far_b));
    alone.push_back(certify(chain[k], chain[k + 1], alone_work));
  }
  EXPECT_EQ(chained, alone);
  // As in an extension: the contact band at each new node, then its edge; the edge reads the
  // band's values at its end.
  std::vector<char> banded;
  OracleCounters banded_work;
  std::vector<Contact> contacts;
  for (std::size_t k = 0; k + 1 < chain.size(); ++k) {
    sv.oracle_samples_below(chain[k + 1], sv.delta(), contacts, true);
    banded.push_back(certify(chain[k], chain[k + 1], banded_work));
  }
  EXPECT_EQ(banded, alone);
  EXPECT_EQ(banded_work.points, alone_work.points);
  EXPECT_GT(banded_work.reused_points, chained_work.reused_points);
  const auto passed = std::count(chained.begin(), chained.end(), 1);
  EXPECT_GT(passed, 50);
  EXPECT_LT(passed, 350);
  // Reused values count as points, so both read the same number; measured: 0.40 of the chained
  // edges' values are reused (284 of the 400 edges pass).
  EXPECT_EQ(chained_work.points, alone_work.points);
  EXPECT_EQ(alone_work.reused_points, 0u);
  EXPECT_GT(chained_work.reused_points, 0.3 * chained_work.points)
      << chained_work.reused_points << " of " << chained_work.points;
}

}  // namespace
}  // namespace cmg
