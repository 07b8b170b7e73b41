#pragma once
// Clustering of contact constraint rows into the few constraints a contact step projects
// against. Two rules:
//   greedy - deepest contact first, a row joins the first cluster within a cosine (ours:
//            deterministic, O(n x clusters), keeps each cluster's most penetrating row);
//   kmeans - TR-RRT's (tr-rrt-notes.md 2.3): K-means on the raw 6-D rows for k in {2, 3}
//            (k <= n - 1), the k with the best silhouette wins; the cluster centres (mean rows)
//            are the constraints; with at most 2 contacts only the deepest row is used.
//            Lloyd's iterations from a farthest-point initialization, so it is deterministic.
#include <string>
#include <vector>

#include "planner/geometry/clearance_oracle.h"

namespace cmg {

enum class ContactClustering { kGreedy, kKMeans };
const char* to_string(ContactClustering c);
/// "greedy" | "kmeans"; anything else is an InputError naming the value.
ContactClustering parse_contact_clustering(const std::string& name);

/// Visits `contacts` deepest first (without reordering them) and writes at most `max_clusters`
/// rows to `clusters`: a row within `cosine` of a kept one joins it.
void cluster_greedy(const std::vector<Contact>& contacts, int max_clusters, double cosine,
                    std::vector<ConstraintRow>& clusters);

/// Sorts `contacts` deepest first and writes TR-RRT's K-means constraint rows to `clusters`.
void cluster_kmeans(std::vector<Contact>& contacts, std::vector<ConstraintRow>& clusters);

/// Lloyd's K-means on `points` from a farthest-point initialization (first centre: points[0]).
/// Returns the assignment; `centres` receives the k means. Exposed for the tests.
std::vector<int> kmeans(const std::vector<ConstraintRow>& points, int k,
                        std::vector<ConstraintRow>& centres);

/// Mean silhouette (Euclidean) of an assignment into k clusters; a point alone in its cluster
/// scores 0 (scikit-learn's convention). Exposed for the tests.
double silhouette(const std::vector<ConstraintRow>& points, const std::vector<int>& label, int k);

}  // namespace cmg
