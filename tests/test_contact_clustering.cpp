// Contact clustering: K-means against brute force, the silhouette against a hand computation,
// and TR-RRT's choice of k.
#include <gtest/gtest.h>

#include <limits>
#include <random>

#include "planner/contact_clustering.h"

namespace cmg {
namespace {

ConstraintRow row(double a, double b = 0, double c = 0) {
  ConstraintRow r = ConstraintRow::Zero();
  r << a, b, c, 0.1 * a, -0.2 * b, 0.3 * c;
  return r;
}

// Points scattered around the given centres (radius `spread`), `per` points each.
std::vector<ConstraintRow> blobs(const std::vector<ConstraintRow>& centres, int per, double spread,
                                 unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-spread, spread);
  std::vector<ConstraintRow> points;
  for (int i = 0; i < per; ++i)
    for (const auto& c : centres) {
      ConstraintRow p = c;
      for (int d = 0; d < 6; ++d) p[d] += u(rng);
      points.push_back(p);
    }
  return points;
}

double sse(const std::vector<ConstraintRow>& points, const std::vector<int>& label, int k) {
  std::vector<ConstraintRow> sum(k, ConstraintRow::Zero());
  std::vector<int> count(k, 0);
  for (std::size_t i = 0; i < points.size(); ++i) sum[label[i]] += points[i], ++count[label[i]];
  double total = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    total += (points[i] - sum[label[i]] / std::max(1, count[label[i]])).squaredNorm();
  return total;
}

TEST(ContactClustering, KMeansReachesTheBruteForceOptimumOnSeparatedClusters) {
  for (unsigned seed = 1; seed <= 5; ++seed) {
    SCOPED_TRACE(seed);
    const auto points = blobs({row(1, 0), row(0, 1), row(-1, -1)}, 4, 0.3, seed);  // 12 points
    for (int k = 2; k <= 3; ++k) {
      std::vector<ConstraintRow> centres;
      const std::vector<int> label = kmeans(points, k, centres);
      ASSERT_EQ(static_cast<int>(centres.size()), k);
      // Every assignment of the 12 points to k labels (k^12 <= 531,441).
      double best = std::numeric_limits<double>::infinity();
      std::vector<int> l(points.size(), 0);
      for (;;) {
        best = std::min(best, sse(points, l, k));
        std::size_t i = 0;
        while (i < l.size() && ++l[i] == k) l[i++] = 0;
        if (i == l.size()) break;
      }
      EXPECT_NEAR(sse(points, label, k), best, 1e-9 * (1 + best));
      // The centres are the means of their points.
      std::vector<ConstraintRow> sum(k, ConstraintRow::Zero());
      std::vector<int> count(k, 0);
      for (std::size_t i = 0; i < points.size(); ++i) sum[label[i]] += points[i], ++count[label[i]];
      for (int c = 0; c < k; ++c) EXPECT_LT((sum[c] / count[c] - centres[c]).norm(), 1e-12);
    }
  }
}

TEST(ContactClustering, SilhouetteMatchesAHandComputation) {
  // 1-D along the first axis: {0, 1} and {10, 12}.
  std::vector<ConstraintRow> points;
  for (double x : {0.0, 1.0, 10.0, 12.0}) {
    ConstraintRow r = ConstraintRow::Zero();
    r[0] = x;
    points.push_back(r);
  }
  const std::vector<int> label = {0, 0, 1, 1};
  // s(0): a = 1, b = (10 + 12) / 2 = 11; s(1): a = 1, b = (9 + 11) / 2 = 10;
  // s(10): a = 2, b = (10 + 9) / 2 = 9.5; s(12): a = 2, b = (12 + 11) / 2 = 11.5.
  const double expected =
      ((11 - 1) / 11.0 + (10 - 1) / 10.0 + (9.5 - 2) / 9.5 + (11.5 - 2) / 11.5) / 4;
  EXPECT_NEAR(silhouette(points, label, 2), expected, 1e-12);
  // A singleton scores 0: {0, 1, 10} and {12}.
  const std::vector<int> label2 = {0, 0, 0, 1};
  // s(0): a = (1 + 10) / 2 = 5.5, b = 12; s(1): a = (1 + 9) / 2 = 5, b = 11;
  // s(10): a = (10 + 9) / 2 = 9.5, b = 2; s(12) = 0.
  const double expected2 = ((12 - 5.5) / 12 + (11 - 5) / 11.0 + (2 - 9.5) / 9.5) / 4;
  EXPECT_NEAR(silhouette(points, label2, 2), expected2, 1e-12);
}

std::vector<Contact> contacts_of(const std::vector<ConstraintRow>& rows) {
  std::vector<Contact> out(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    out[i].row = rows[i];
    out[i].distance = -0.001f * static_cast<float>(i % 5);
  }
  return out;
}

TEST(ContactClustering, KMeansChoosesKBySilhouetteLikeTrRrt) {
  std::vector<ConstraintRow> clusters;
  auto two = contacts_of(blobs({row(1, 0), row(0, 1)}, 6, 0.05, 7));
  cluster_kmeans(two, clusters);
  EXPECT_EQ(clusters.size(), 2u);
  auto three = contacts_of(blobs({row(1, 0), row(0, 1), row(0, 0, 1)}, 6, 0.05, 8));
  cluster_kmeans(three, clusters);
  ASSERT_EQ(clusters.size(), 3u);
  // Each centre is near one of the blob centres.
  for (const auto& c : clusters) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const auto& t : {row(1, 0), row(0, 1), row(0, 0, 1)})
      nearest = std::min(nearest, (c - t).norm());
    EXPECT_LT(nearest, 0.05);
  }
  // Two contacts: only the deepest row (k = 1); three contacts: k = 2 at most.
  auto pair = contacts_of({row(1, 0), row(0, 1)});
  pair[1].distance = -0.004f;
  cluster_kmeans(pair, clusters);
  ASSERT_EQ(clusters.size(), 1u);
  EXPECT_EQ(clusters[0], row(0, 1));
  auto triple = contacts_of({row(1, 0), row(0, 1), row(0, 0, 1)});
  cluster_kmeans(triple, clusters);
  EXPECT_EQ(clusters.size(), 2u);
  std::vector<Contact> none;
  cluster_kmeans(none, clusters);
  EXPECT_TRUE(clusters.empty());
}

TEST(ContactClustering, NamesRoundTripAndTyposAreRejected) {
  EXPECT_EQ(parse_contact_clustering(to_string(ContactClustering::kKMeans)),
            ContactClustering::kKMeans);
  EXPECT_EQ(parse_contact_clustering(to_string(ContactClustering::kGreedy)),
            ContactClustering::kGreedy);
  EXPECT_ANY_THROW(parse_contact_clustering("k-means"));
}

}  // namespace
}  // namespace cmg
