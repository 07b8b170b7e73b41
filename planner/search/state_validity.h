#pragma once
// The planner's view of the clearance oracle: chart configurations in a (randomly rotated) world
// frame, state validity, and certified straight edges.
#include <cstdint>
#include <limits>
#include <vector>

#include "planner/geometry/clearance_oracle.h"
#include "planner/geometry/metric.h"

namespace cmg {

struct EdgeCheckStats {
  std::uint64_t edges = 0;
  std::uint64_t checks = 0;  ///< oracle threshold queries
};

class StateValidity {
 public:
  explicit StateValidity(const ClearanceOracle& oracle);

  /// The planner's world is the oracle's world rotated by `frame` (random rotations, paper
  /// Algorithm 1); the SDF stays as built and lookups rotate back.
  void set_frame(const Eigen::Matrix3d& frame) { frame_ = frame; }
  const Eigen::Matrix3d& frame() const { return frame_; }
  Eigen::Isometry3d oracle_pose(const Config& q) const;

  double delta() const { return oracle_.config().delta; }
  bool valid(const Config& q) const;
  /// The reverse direction alone (static samples in the moving grid) above threshold.
  bool above_reverse(const Config& q, double threshold) const {
    return oracle_.is_above_reverse(oracle_pose(q), threshold);
  }
  double clearance(const Config& q) const;  ///< both directions when enabled
  std::size_t contacts(const Config& q, std::vector<Contact>& out) const {
    return oracle_.contacts(q, out, frame_);
  }
  /// Every moving sample with d < threshold (rows in this frame's chart); with `reverse` also
  /// every static sample below it in the moving part's grid (when the oracle has that direction).
  std::size_t oracle_samples_below(const Config& q, double threshold, std::vector<Contact>& out,
                                   bool reverse = false) const {
    constexpr double kAll = -std::numeric_limits<double>::infinity();
    oracle_.samples_in_band(q, out, kAll, threshold, frame_);
    if (reverse) oracle_.append_reverse_in_band(q, out, kAll, threshold, frame_);
    return out.size();
  }

  /// True iff every configuration on the chart segment a -> b is valid, certified by a
  /// displacement bound (ClearanceOracle::certify_motion: a sample whose values at the ends of a
  /// sub-segment exceed -delta + L * travel / 2 is valid throughout; the rest are bisected).
  /// Edges longer than 2 x probe_spacing (displacement) are first probed at single
  /// configurations in bisection order so that bad ones fail fast. Fails when a sub-segment
  /// shorter than `resolution` (displacement) is still undecided.
  bool edge_valid(const Config& a, const Config& b, EdgeCheckStats* stats = nullptr) const;

  /// Bound on how far any sample point moves along a -> b (both directions considered).
  double displacement(const Config& a, const Config& b) const;

  double lipschitz() const { return lipschitz_; }
  double resolution = 1e-5;
  double probe_spacing = 0.1;  ///< displacement between probes of a long edge (0 = no probes)

 private:
  const ClearanceOracle& oracle_;
  Eigen::Matrix3d frame_ = Eigen::Matrix3d::Identity();
  double moving_radius_ = 0.0;  ///< max |p| over the moving samples (moving frame)
  double static_radius_ = 0.0;  ///< max |x| over the static samples (0 when no reverse)
  double moving_eps_ = 0.0;     ///< guaranteed |G - d| of the moving part's grid
  double lipschitz_ = 0.0;
};

}  // namespace cmg
