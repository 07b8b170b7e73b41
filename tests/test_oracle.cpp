// Clearance oracle against brute force: exact F(q) over the grid, F(q) against exact geometry
// within the grid's error bound, validity decisions, contacts and constraint rows.
#include <gtest/gtest.h>

#include <cstdio>
#include <random>

#include "models/surface_sampler.h"
#include "planner/geometry/clearance_oracle.h"
#include "planner/search/state_validity.h"
#include "tests/test_helpers.h"

namespace cmg {
namespace {

struct Fixture {
  Mesh static_mesh = test::torus_mesh(0.5, 0.15, 40, 20);
  Mesh moving_mesh = test::box_mesh({-0.1, -0.05, -0.05}, {0.1, 0.05, 0.05});
  std::shared_ptr<const SdfGrid> static_sdf;
  std::shared_ptr<const SdfGrid> moving_sdf;
  SurfaceSamples moving_samples, static_samples;
  std::unique_ptr<ClearanceOracle> oracle;

  explicit Fixture(int samples = 3000) {
    SdfGridConfig c;
    c.resolution = 72;
    c.padding = 0.15;
    static_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(static_mesh, c));
    moving_sdf = std::make_shared<const SdfGrid>(SdfGrid::build(moving_mesh, c));
    moving_samples = sample_surface(moving_mesh, samples, 3);
    static_samples = sample_surface(static_mesh, samples, 4);
    oracle = std::make_unique<ClearanceOracle>(static_sdf, moving_samples.points, OracleConfig{},
                                               moving_sdf, static_samples.points);
  }

  // Configurations whose box centre lies near the torus surface, random orientation.
  Config near_contact(std::mt19937_64& rng) const {
    std::uniform_real_distribution<double> u(-M_PI, M_PI), s(-0.12, 0.12);
    const double a = u(rng), b = u(rng);
    const double r = 0.5 + (0.15 + 0.05 + s(rng)) * std::cos(b);
    Config q;
    q << r * std::cos(a), r * std::sin(a), (0.2 + s(rng)) * std::sin(b), u(rng), u(rng) / 2, u(rng);
    return q;
  }
};

float brute_grid_min(const SdfGrid& grid, const std::vector<Eigen::Vector3f>& points,
                     const Eigen::Isometry3d& pose) {
  float m = std::numeric_limits<float>::infinity();
  for (const auto& p : points) m = std::min(m, grid.value((pose * p.cast<double>()).cast<float>()));
  return m;
}

TEST(Oracle, ClearanceEqualsBruteForceOverTheGrid) {
  const Fixture f;
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> wide(-1.2, 1.2), ang(-M_PI, M_PI);
  for (int n = 0; n < 400; ++n) {
    Config q = f.near_contact(rng);
    if (n % 4 == 0) q << wide(rng), wide(rng), wide(rng), ang(rng), ang(rng) / 2, ang(rng);
    const auto pose = config_to_isometry(q);
    const float brute = brute_grid_min(*f.static_sdf, f.moving_samples.points, pose);
    EXPECT_NEAR(f.oracle->clearance(pose), brute, 2e-6) << "config " << q.transpose();
    const float brute_rev = brute_grid_min(*f.moving_sdf, f.static_samples.points, pose.inverse());
    EXPECT_NEAR(f.oracle->reverse_clearance(pose), brute_rev, 2e-6);
  }
}

TEST(Oracle, ClearanceMatchesExactGeometryWithinGridBound) {
  // |trilinear - d| <= h*sqrt(3)/2 where all 8 corners are exact (band), and adds the far-field
  // node error h*sqrt(3)/2 otherwise: bound h*sqrt(3) everywhere. The minimum over samples of
  // values each within the bound is itself within the bound.
  const Fixture f(400);
  const double bound = f.static_sdf->spacing() * std::sqrt(3.0) + 1e-5;
  std::mt19937_64 rng(5);
  double worst = 0;
  for (int n = 0; n < 40; ++n) {
    const auto pose = config_to_isometry(f.near_contact(rng));
    double exact = std::numeric_limits<double>::infinity();
    for (const auto& p : f.moving_samples.points)
      exact = std::min(exact, test::brute_signed_distance(f.static_mesh, pose * p.cast<double>()));
    const double err = std::abs(f.oracle->clearance(pose) - exact);
    worst = std::max(worst, err);
    EXPECT_LE(err, bound) << "exact " << exact;
  }
  RecordProperty("worst_error_over_spacing", std::to_string(worst / f.static_sdf->spacing()));
}

TEST(Oracle, ValidityDecisionsAgreeWithClearance) {
  const Fixture f;
  std::mt19937_64 rng(8);
  int valid = 0, invalid = 0;
  for (int n = 0; n < 2000; ++n) {
    const auto pose = config_to_isometry(f.near_contact(rng));
    const double F = f.oracle->combined_clearance(pose);
    for (double t : {F - 1e-4, F + 1e-4, -0.005, 0.0, 0.02}) {
      if (std::abs(F - t) < 1e-5 && t != F - 1e-4 && t != F + 1e-4) continue;  // float ties
      EXPECT_EQ(f.oracle->is_above(pose, t), F > t) << "F " << F << " threshold " << t;
    }
    (F > -0.005 ? valid : invalid)++;
  }
  // The fixture must exercise both outcomes, or this test proves nothing.
  EXPECT_GT(valid, 200);
  EXPECT_GT(invalid, 200);
}

TEST(Oracle, ContactsMatchBruteForceAndRowsMatchFiniteDifferences) {
  const Fixture f;
  std::mt19937_64 rng(13);
  std::vector<Contact> contacts;
  contacts.reserve(4096);
  const auto& pts = f.oracle->moving_samples().points();
  int rows_checked = 0, rows_bad = 0;
  for (int n = 0; n < 300; ++n) {
    const Config q = f.near_contact(rng);
    const auto pose = config_to_isometry(q);
    f.oracle->contacts(q, contacts);
    std::size_t brute = 0;
    for (const auto& p : pts)
      if (std::abs(f.static_sdf->value((pose * p.cast<double>()).cast<float>())) < 0.005f) ++brute;
    EXPECT_EQ(contacts.size(), brute);
    for (const auto& c : contacts) {
      const Eigen::Vector3d local = pts[c.sample].cast<double>();
      for (int a = 0; a < 6; ++a) {
        const double eps = 2e-4;
        Config hi = q, lo = q;
        hi[a] += eps;
        lo[a] -= eps;
        const double fd = (f.static_sdf->value((config_to_isometry(hi) * local).cast<float>()) -
                           f.static_sdf->value((config_to_isometry(lo) * local).cast<float>())) /
                          (2 * eps);
        ++rows_checked;
        // Float lookups limit FD precision to ~1e-3; a step across a cell face may hit a kink.
        if (std::abs(fd - c.row[a]) > 5e-3 * (1 + std::abs(fd))) ++rows_bad;
      }
    }
  }
  EXPECT_GT(rows_checked, 1000);
  EXPECT_LT(rows_bad, rows_checked / 100) << rows_bad << " of " << rows_checked;
}

TEST(Oracle, ReverseContactsMatchBruteForceAndRowsMatchFiniteDifferences) {
  // Static samples in the moving part's grid, in a rotated planner frame: count against brute
  // force, rows against central differences of G_moving(T(q)^-1 x) in that frame's chart.
  const Fixture f;
  std::mt19937_64 rng(29);
  const Eigen::Matrix3d frame = random_rotation(rng);
  const auto& pts = f.oracle->reverse_samples().points();
  std::vector<Contact> contacts;
  auto value = [&](const Config& q_rot, const Eigen::Vector3f& x) {
    const Eigen::Isometry3d pose = config_to_isometry(rotate_config(frame.transpose(), q_rot));
    return f.moving_sdf->value((pose.inverse() * x.cast<double>()).cast<float>());
  };
  int rows_checked = 0, rows_bad = 0;
  std::size_t found = 0;
  for (int n = 0; n < 300; ++n) {
    const Config q = rotate_config(frame, f.near_contact(rng));  // a chart point in the frame
    contacts.assign(3, Contact{});                               // appended after these
    f.oracle->append_reverse_in_band(q, contacts, -0.005, 0.005, frame);
    std::size_t brute = 0;
    for (const auto& p : pts)
      if (std::abs(value(q, p)) < 0.005f) ++brute;
    ASSERT_EQ(contacts.size(), 3 + brute);
    found += brute;
    for (std::size_t i = 3; i < contacts.size(); ++i) {
      const Contact& c = contacts[i];
      EXPECT_TRUE(c.reverse);
      EXPECT_NEAR(c.distance, value(q, pts[c.sample]), 1e-5);
      for (int a = 0; a < 6; ++a) {
        const double eps = 2e-4;
        Config hi = q, lo = q;
        hi[a] += eps;
        lo[a] -= eps;
        const double fd = (value(hi, pts[c.sample]) - value(lo, pts[c.sample])) / (2 * eps);
        ++rows_checked;
        if (std::abs(fd - c.row[a]) > 5e-3 * (1 + std::abs(fd))) ++rows_bad;
      }
    }
  }
  EXPECT_GT(found, 200u);
  EXPECT_GT(rows_checked, 1000);
  EXPECT_LT(rows_bad, rows_checked / 100) << rows_bad << " of " << rows_checked;
}

// Uniform configurations (mostly separated or deep: the cases the surface boxes and bricks
// decide) and the refine's positive thresholds: every answer equals brute force over the grid.
TEST(Oracle, UniformConfigurationsAndPositiveThresholdsMatchBruteForce) {
  const Fixture f;
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> t(-1.0, 1.0), a(-M_PI, M_PI);
  int above = 0, below = 0;
  for (int n = 0; n < 600; ++n) {
    Config q;
    q << t(rng), t(rng), t(rng), a(rng), a(rng) / 2, a(rng);
    const auto pose = config_to_isometry(q);
    const float forward = brute_grid_min(*f.static_sdf, f.moving_samples.points, pose);
    const float reverse = brute_grid_min(*f.moving_sdf, f.static_samples.points, pose.inverse());
    ASSERT_NEAR(f.oracle->clearance(pose), forward, 2e-6) << q.transpose();
    ASSERT_NEAR(f.oracle->reverse_clearance(pose), reverse, 2e-6) << q.transpose();
    const float both = std::min(forward, reverse);
    for (double threshold : {-0.005, 0.0, 0.01, 0.05, 0.2, 0.6}) {
      if (std::abs(both - threshold) < 1e-5 || std::abs(forward - threshold) < 1e-5) continue;
      EXPECT_EQ(f.oracle->is_above(pose, threshold), both > threshold) << q.transpose();
      EXPECT_EQ(f.oracle->is_above_forward(pose, threshold), forward > threshold);
      (both > threshold ? above : below)++;
    }
  }
  EXPECT_GT(above, 500);
  EXPECT_GT(below, 500);
}

TEST(Oracle, FarAndDeepConfigurations) {
  const Fixture f;
  Config far;
  far << 3, 3, 3, 0.1, 0.2, 0.3;
  EXPECT_TRUE(f.oracle->is_valid(far));
  EXPECT_GT(f.oracle->clearance(far), 3.0);
  Config deep;  // box centre on the torus core circle
  deep << 0.5, 0, 0, 0, 0, 0;
  EXPECT_FALSE(f.oracle->is_valid(deep));
  EXPECT_LT(f.oracle->clearance(deep), -0.05);
}

// Certified edges (both directions) against a dense check of the same grids: short edges near
// the torus, some of them reaching free space, so that both ends' values (and their difference)
// vary. Any accepted edge must stay above -delta at 400 points; enough accepted edges come close
// to -delta that an optimistic bound fails it (the end-value bound with a fifth of its Lipschitz
// term, or none, does; with half of it, it does not: L = 1.95 against a gradient norm near 1).
TEST(Oracle, CertifiedEdgesStayValidWhenCheckedDensely) {
  const Fixture f;
  const StateValidity sv(*f.oracle);
  std::mt19937_64 rng(41);
  std::normal_distribution<double> step(0.0, 1.0);
  int accepted = 0, rejected = 0, tight = 0, uneven = 0;
  for (int n = 0; n < 1500; ++n) {
    const Config a = f.near_contact(rng);
    if (!sv.valid(a)) continue;
    Config b = a;
    const double len = n % 3 == 0 ? 0.15 : n % 3 == 1 ? 0.03 : 0.4;
    for (int i = 0; i < 6; ++i) b[i] += len * step(rng) * (i < 3 ? 1.0 : 2.0);
    if (!sv.valid(b)) continue;
    if (!sv.edge_valid(a, b)) {
      ++rejected;
      continue;
    }
    ++accepted;
    double lowest = std::numeric_limits<double>::infinity();
    for (int s = 0; s <= 400; ++s)
      lowest = std::min(lowest, sv.clearance(interpolate(a, b, s / 400.0)));
    EXPECT_GT(lowest, -sv.delta()) << a.transpose() << " -> " << b.transpose();
    tight += lowest < 0.02;
    uneven += std::abs(sv.clearance(a) - sv.clearance(b)) > 0.05;
  }
  EXPECT_GT(accepted, 200);
  EXPECT_GT(rejected, 30);
  EXPECT_GT(tight, 50);
  EXPECT_GT(uneven, 50);
}

// Motions too long to certify must be refused, not crash (`plan --eta 1e20` did, both ways):
// - 5e11: one ulp of t near the contact end still moves a sample by more than the resolution
//   (1e-5), so the bisection cannot split its interval; it recursed on it until the stack
//   overflowed;
// - 1e20: beyond kMaxCertifiedReach; float norms overflow there, and a NaN radius indexed the
//   surface bricks out of range.
TEST(Oracle, AnEdgeTooLongToCertifyIsRefused) {
  const Fixture f;
  StateValidity sv(*f.oracle);
  sv.probe_spacing = 0.0;  // the certificate alone
  // An end just above -delta (bisected from free space to the torus core), so that near it
  // the bisection must go down to the resolution rather than settle by the Lipschitz bound.
  Config free, deep;
  free << 0.5, 0, 0.4, 0, 0, 0;
  deep << 0.5, 0, 0, 0, 0, 0;
  for (int i = 0; i < 60; ++i) {
    const Config mid = 0.5 * (free + deep);
    (sv.valid(mid) ? free : deep) = mid;
  }
  const Config near = free;
  ASSERT_LT(sv.clearance(near), -sv.delta() + 1e-6);
  for (double length : {5e11, 1e20}) {
    Config far = near;
    far[0] += length;
    ASSERT_TRUE(sv.valid(far));
    EXPECT_FALSE(sv.edge_valid(far, near)) << length;
    EXPECT_FALSE(sv.edge_valid(near, far)) << length;
  }
}

TEST(Oracle, ProbedEdgesGetTheCertificatesAnswerWithLessWork) {
  // Probing long edges at single configurations first may only save work: every edge gets the
  // certificate's own answer, and long rejected edges cost fewer sample evaluations.
  const Fixture f;
  StateValidity probed(*f.oracle), plain(*f.oracle);
  plain.probe_spacing = 0.0;
  std::mt19937_64 rng(43);
  std::normal_distribution<double> step(0.0, 1.0);
  int long_rejected = 0, long_accepted = 0;
  std::uint64_t probed_points = 0, plain_points = 0;
  for (int n = 0; n < 3000; ++n) {
    const Config a = f.near_contact(rng);
    if (!plain.valid(a)) continue;
    Config b = n % 2 ? f.near_contact(rng) : a;
    if (n % 2 == 0)
      for (int i = 0; i < 6; ++i) b[i] += (n % 4 ? 0.03 : 0.3) * step(rng);
    if (!plain.valid(b)) continue;
    const std::uint64_t p0 = oracle_counters().points;
    const bool want = plain.edge_valid(a, b);
    const std::uint64_t p1 = oracle_counters().points;
    const bool got = probed.edge_valid(a, b);
    const std::uint64_t p2 = oracle_counters().points;
    ASSERT_EQ(got, want) << a.transpose() << " -> " << b.transpose();
    if (plain.displacement(a, b) > 2.0 * probed.probe_spacing) {
      (want ? long_accepted : long_rejected) += 1;
      if (!want) {
        plain_points += p1 - p0;
        probed_points += p2 - p1;
      }
    }
  }
  std::printf("long edges: %d rejected, %d accepted; rejected ones cost %llu vs %llu points\n",
              long_rejected, long_accepted, static_cast<unsigned long long>(probed_points),
              static_cast<unsigned long long>(plain_points));
  EXPECT_GT(long_rejected, 100);
  EXPECT_GT(long_accepted, 10);
  EXPECT_LT(probed_points, plain_points / 2);
}

}  // namespace
}  // namespace cmg
