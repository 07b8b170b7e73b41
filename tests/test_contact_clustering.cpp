// Contact clustering: K-means against brute force, the silhouette against a hand computation,
// TR-RRT's choice of k, and the greedy clusters by hand and against their definition.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>
#include <random>

#include "planner/search/contact_clustering.h"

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

Contact contact(const ConstraintRow& r, float distance) {
  Contact c;
  c.row = r;
  c.distance = distance;
  return c;
}

// Greedy clusters by hand: deepest first, a row within the cosine of a kept one joins it, a zero
// row is skipped, at most max_clusters rows; the contacts keep their order.
TEST(ContactClustering, GreedyKeepsTheDeepestRowOfEachDirection) {
  ConstraintRow e[4];
  for (int i = 0; i < 4; ++i) e[i] = ConstraintRow::Unit(i);
  const ConstraintRow near_e0 = (e[0] + 0.1 * e[1]).eval();  // cosine 0.995 with e0
  const std::vector<Contact> contacts = {
      contact(e[0], -3.0f),    contact(2.0 * e[1], -1.0f), contact(ConstraintRow::Zero(), -9.0f),
      contact(near_e0, -5.0f), contact(-e[0], -2.0f),      contact(e[2], -0.5f),
      contact(e[3], -0.1f)};
  std::vector<ConstraintRow> clusters;
  cluster_greedy(contacts, 4, 0.9, clusters);
  ASSERT_EQ(clusters.size(), 4u);
  EXPECT_EQ(clusters[0], near_e0);  // the deepest; e0 (-3) joins it
  EXPECT_EQ(clusters[1], -e[0]);
  EXPECT_EQ(clusters[2], 2.0 * e[1]);  // the row as it is, not normalized
  EXPECT_EQ(clusters[3], e[2]);        // the fourth: e3 is left out
  EXPECT_EQ(contacts[0].distance, -3.0f);
  cluster_greedy(contacts, 8, 0.9, clusters);
  EXPECT_EQ(clusters.size(), 5u);
  cluster_greedy(contacts, 8, 0.999, clusters);  // now e0 and near_e0 are two directions
  EXPECT_EQ(clusters.size(), 6u);
  cluster_greedy({}, 4, 0.9, clusters);
  EXPECT_TRUE(clusters.empty());
}

// Against the definition on random contacts: sort a copy deepest first, then keep each row whose
// cosine with every kept row is at most the threshold.
TEST(ContactClustering, GreedyMatchesTheDefinitionOnRandomContacts) {
  std::mt19937 rng(7);
  std::normal_distribution<double> g;
  std::uniform_real_distribution<float> depth(-0.01f, 0.005f);
  for (int trial = 0; trial < 50; ++trial) {
    std::vector<Contact> contacts;
    const int n = 1 + trial * 7;
    for (int i = 0; i < n; ++i) {
      ConstraintRow r;
      for (int d = 0; d < 6; ++d) r[d] = g(rng);
      contacts.push_back(contact(r, depth(rng)));
    }
    const int max_clusters = 1 + trial % 6;
    const double cosine = trial % 2 ? 0.9 : 0.5;
    std::vector<Contact> sorted = contacts;
    std::stable_sort(sorted.begin(), sorted.end(),
                     [](const Contact& a, const Contact& b) { return a.distance < b.distance; });
    std::vector<ConstraintRow> expected;
    for (const auto& c : sorted) {
      bool joins = false;
      for (const auto& k : expected)
        joins = joins || k.normalized().dot(c.row.normalized()) > cosine;
      if (!joins) expected.push_back(c.row);
      if (static_cast<int>(expected.size()) == max_clusters) break;
    }
    std::vector<ConstraintRow> clusters;
    cluster_greedy(contacts, max_clusters, cosine, clusters);
    ASSERT_EQ(clusters.size(), expected.size()) << trial;
    for (std::size_t i = 0; i < clusters.size(); ++i)
      EXPECT_TRUE(clusters[i] == expected[i]) << trial << " " << i;
  }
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
