#include "planner/search/contact_clustering.h"

#include "models/error.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

namespace cmg {

const char* to_string(ContactClustering c) {
  return c == ContactClustering::kKMeans ? "kmeans" : "greedy";
}

ContactClustering parse_contact_clustering(const std::string& name) {
  if (name == "greedy") return ContactClustering::kGreedy;
  if (name == "kmeans") return ContactClustering::kKMeans;
  throw InputError("--clustering must be greedy or kmeans, got \"" + name + "\"");
}

namespace {
void sort_deepest_first(std::vector<Contact>& contacts) {
  std::sort(contacts.begin(), contacts.end(),
            [](const Contact& a, const Contact& b) { return a.distance < b.distance; });
}
}  // namespace

void cluster_greedy(const std::vector<Contact>& contacts, int max_clusters, double cosine,
                    std::vector<ConstraintRow>& clusters) {
  clusters.clear();
  // Sorting (distance, index) keys instead of the 88-byte contacts: std::sort makes the same
  // comparisons on the same distances, so the visiting order (ties included) is the one sorting
  // the contacts gave, at a fraction of the moves (the sort was 7 % of an 08862 run).
  thread_local std::vector<std::pair<float, int>> order;
  order.resize(contacts.size());
  for (std::size_t i = 0; i < contacts.size(); ++i)
    order[i] = {contacts[i].distance, static_cast<int>(i)};
  std::sort(order.begin(), order.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& key : order) {
    const Contact& contact = contacts[key.second];
    const double n = contact.row.norm();
    if (n < 1e-9) continue;
    const ConstraintRow r = contact.row / n;
    bool merged = false;
    for (const auto& k : clusters)
      if (k.dot(r) / k.norm() > cosine) {
        merged = true;
        break;
      }
    if (merged) continue;
    clusters.push_back(contact.row);
    if (static_cast<int>(clusters.size()) >= max_clusters) break;
  }
}

std::vector<int> kmeans(const std::vector<ConstraintRow>& points, int k,
                        std::vector<ConstraintRow>& centres) {
  constexpr int kMaxIterations = 100;
  const std::size_t n = points.size();
  centres.clear();
  if (n == 0 || k < 1) return {};
  centres.push_back(points[0]);
  std::vector<double> nearest(n, std::numeric_limits<double>::infinity());
  while (static_cast<int>(centres.size()) < k) {
    std::size_t far = 0;
    for (std::size_t i = 0; i < n; ++i) {
      nearest[i] = std::min(nearest[i], (points[i] - centres.back()).squaredNorm());
      if (nearest[i] > nearest[far]) far = i;
    }
    centres.push_back(points[far]);
  }
  std::vector<int> label(n, -1);
  for (int it = 0; it < kMaxIterations; ++it) {
    bool changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      int best = 0;
      double best_d = (points[i] - centres[0]).squaredNorm();
      for (int c = 1; c < k; ++c) {
        const double d = (points[i] - centres[c]).squaredNorm();
        if (d < best_d) best_d = d, best = c;
      }
      if (label[i] != best) label[i] = best, changed = true;
    }
    if (!changed) break;
    std::vector<ConstraintRow> sum(k, ConstraintRow::Zero());
    std::vector<int> count(k, 0);
    for (std::size_t i = 0; i < n; ++i) sum[label[i]] += points[i], ++count[label[i]];
    for (int c = 0; c < k; ++c)
      if (count[c] > 0) centres[c] = sum[c] / count[c];  // an emptied cluster keeps its centre
  }
  return label;
}

double silhouette(const std::vector<ConstraintRow>& points, const std::vector<int>& label, int k) {
  const std::size_t n = points.size();
  if (n == 0) return 0.0;
  std::vector<int> count(k, 0);
  for (int l : label) ++count[l];
  std::vector<double> to(k);
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    if (count[label[i]] <= 1) continue;  // s(i) = 0
    std::fill(to.begin(), to.end(), 0.0);
    for (std::size_t j = 0; j < n; ++j)
      if (j != i) to[label[j]] += (points[i] - points[j]).norm();
    const double a = to[label[i]] / (count[label[i]] - 1);
    double b = std::numeric_limits<double>::infinity();
    for (int c = 0; c < k; ++c)
      if (c != label[i] && count[c] > 0) b = std::min(b, to[c] / count[c]);
    if (!std::isfinite(b)) continue;  // a single non-empty cluster
    const double m = std::max(a, b);
    if (m > 0) total += (b - a) / m;
  }
  return total / static_cast<double>(n);
}

void cluster_kmeans(std::vector<Contact>& contacts, std::vector<ConstraintRow>& clusters) {
  clusters.clear();
  if (contacts.empty()) return;
  sort_deepest_first(contacts);
  if (contacts.size() <= 2) {
    clusters.push_back(contacts[0].row);
    return;
  }
  thread_local std::vector<ConstraintRow> points, centres;
  points.clear();
  for (const auto& c : contacts) points.push_back(c.row);
  double best_score = -std::numeric_limits<double>::infinity();
  for (int k = 2; k <= 3 && k <= static_cast<int>(points.size()) - 1; ++k) {
    const std::vector<int> label = kmeans(points, k, centres);
    const double score = silhouette(points, label, k);
    if (score > best_score) best_score = score, clusters = centres;
  }
}

}  // namespace cmg
