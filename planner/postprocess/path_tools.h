#pragma once
// Path post-processing and independent dense re-validation.
#include <atomic>
#include <cstdint>
#include <vector>

#include "models/path.h"
#include "models/problem.h"
#include "planner/search/state_validity.h"

namespace cmg {

/// Random shortcuts: replaces the stretch between two path nodes by a straight chart edge when
/// that edge is certified valid. Deterministic for a seed. Returns the number applied. Once
/// `stop` is set (Ctrl-C) no more attempts are made; the path stays valid.
int shortcut(std::vector<Config>& path, const StateValidity& validity, int attempts,
             std::uint64_t seed, const std::atomic<bool>* stop = nullptr);

/// Inserts chart interpolations so that no sample moves more than `max_displacement` between
/// consecutive configurations.
std::vector<Config> densify_chart(const std::vector<Config>& path, const StateValidity& validity,
                                  double max_displacement);

/// Sum of d_C over the path's edges.
double chart_length(const std::vector<Config>& path);

struct Revalidation {
  double min_clearance = 0.0;       ///< normalized, both directions
  std::size_t worst_pose = 0;       ///< index of the output pose before the worst check
  std::size_t checks = 0;
  double resolution = 0.0;          ///< max sample displacement between checks (normalized)
  bool valid = false;               ///< min_clearance > -delta
};

/// Re-validates a path of normalized poses as consumers interpolate it (lerp + slerp between
/// consecutive poses), with exact F(q) at steps where no sample moves more than `resolution`.
/// Independent of the search's certified edges.
Revalidation revalidate(const std::vector<Pose>& poses, const ClearanceOracle& oracle,
                        double resolution);

}  // namespace cmg
