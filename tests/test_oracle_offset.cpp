// OracleConfig::offset (strict mode): every query of an oracle with offset o answers as the same
// oracle without it would about the level set G = o. Clearances drop by o, thresholds and bands
// move by o, and certified motions use the floor o - delta.
#include <gtest/gtest.h>

#include <random>

#include "models/error.h"
#include "models/surface_sampler.h"
#include "planner/geometry/clearance_oracle.h"
#include "planner/search/state_validity.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

struct TwoOracles {
  static constexpr double kOffset = 0.0125;  // a power-of-two fraction: exact shifts in float
  std::shared_ptr<const SdfGrid> ring, block;
  std::unique_ptr<ClearanceOracle> plain, shifted;

  TwoOracles() {
    SdfGridConfig c;
    c.resolution = 64;
    c.padding = 0.15;
    const Mesh torus = test::torus_mesh(0.45, 0.12, 36, 18);
    const Mesh box = test::box_mesh({-0.12, -0.04, -0.04}, {0.12, 0.04, 0.04});
    ring = std::make_shared<const SdfGrid>(SdfGrid::build(torus, c));
    block = std::make_shared<const SdfGrid>(SdfGrid::build(box, c));
    const auto moving = sample_surface(box, 2000, 7).points;
    const auto fixed = sample_surface(torus, 2000, 8).points;
    OracleConfig plain_config;
    plain_config.delta = 0.0025;
    OracleConfig shifted_config = plain_config;
    shifted_config.delta = plain_config.delta + kOffset;  // same floor: offset - delta
    shifted_config.offset = kOffset;
    plain = std::make_unique<ClearanceOracle>(ring, moving, plain_config, block, fixed);
    shifted = std::make_unique<ClearanceOracle>(ring, moving, shifted_config, block, fixed);
  }
};

Config near_ring(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-M_PI, M_PI), s(-0.1, 0.1);
  const double a = u(rng);
  const double r = 0.45 + 0.12 + 0.04 + s(rng);
  Config q;
  q << r * std::cos(a), r * std::sin(a), s(rng), u(rng), u(rng) / 2, u(rng);
  return q;
}

TEST(OracleOffset, QueriesWorkAroundTheOffsetSurface) {
  const TwoOracles o;
  const double k = TwoOracles::kOffset;
  std::mt19937_64 rng(3);
  std::vector<Contact> a, b;
  int valid = 0, band = 0;
  for (int n = 0; n < 300; ++n) {
    const Config q = near_ring(rng);
    const auto pose = config_to_isometry(q);
    EXPECT_DOUBLE_EQ(o.shifted->clearance(pose), o.plain->clearance(pose) - k);
    EXPECT_DOUBLE_EQ(o.shifted->reverse_clearance(pose), o.plain->reverse_clearance(pose) - k);
    for (double t : {-0.02, -0.005, 0.0, 0.01})
      EXPECT_EQ(o.shifted->is_above(pose, t), o.plain->is_above(pose, t + k)) << t;
    // Same floor (offset - delta), so the same validity.
    EXPECT_EQ(o.shifted->is_valid(pose), o.plain->is_valid(pose));
    valid += o.plain->is_valid(pose);
    o.shifted->samples_in_band(q, a, -0.01, 0.01);
    o.plain->samples_in_band(q, b, -0.01 + k, 0.01 + k);
    o.shifted->append_reverse_in_band(q, a, -0.01, 0.01);
    o.plain->append_reverse_in_band(q, b, -0.01 + k, 0.01 + k);
    ASSERT_EQ(a.size(), b.size());
    band += !a.empty();
    for (std::size_t i = 0; i < a.size(); ++i) {
      EXPECT_EQ(a[i].sample, b[i].sample);
      EXPECT_EQ(a[i].reverse, b[i].reverse);
      EXPECT_FLOAT_EQ(a[i].distance, b[i].distance - static_cast<float>(k));
      EXPECT_EQ(a[i].row, b[i].row);
    }
  }
  // Both outcomes were exercised.
  EXPECT_GT(valid, 30);
  EXPECT_LT(valid, 270);
  EXPECT_GT(band, 30);
}

TEST(OracleOffset, CertifiedEdgesAreTheSameAtTheSameFloor) {
  const TwoOracles o;
  const StateValidity plain(*o.plain), shifted(*o.shifted);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> step(0.0, 0.06);
  int certified = 0, tried = 0;
  for (int n = 0; n < 200; ++n) {
    const Config a = near_ring(rng);
    if (!plain.valid(a)) continue;
    Config b = a;
    for (int i = 0; i < 6; ++i) b[i] += step(rng);
    ++tried;
    const bool ok = plain.edge_valid(a, b);
    EXPECT_EQ(shifted.edge_valid(a, b), ok);
    certified += ok;
  }
  EXPECT_GT(certified, 10);
  EXPECT_LT(certified, tried - 10);
}

TEST(OracleOffset, ANonFiniteOrHugeOffsetIsRefused) {
  const TwoOracles o;
  EXPECT_THROW(o.shifted->set_offset(std::nan("")), InputError);
  EXPECT_THROW(o.shifted->set_offset(1.5), InputError);
  o.shifted->set_offset(0.0);
  EXPECT_EQ(o.shifted->config().offset, 0.0);
}

}  // namespace
}  // namespace cmg
