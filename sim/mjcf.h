#pragma once
// MJCF (MuJoCo XML) of a two-part problem in normalized units: the static part's convex pieces
// fixed in the world, the moving part's pieces on one free body, optionally a mocap target welded
// to it for the dynamic replay. The file is self-contained (pieces as inline vertex lists, whose
// hull MuJoCo computes), so `simulate model.xml` opens it.
#include <filesystem>
#include <string>
#include <vector>

#include "models/pose.h"
#include "sim/convex_hull.h"

namespace cmg::sim {

struct MjcfConfig {
  double margin = 0.02;     ///< contacts are reported below this distance, forces only below 0
  double timestep = 0.001;  ///< dynamic replay step (s)
  double friction = 0.1;    ///< sliding friction; low so grazing contacts do not jam
  double contact_timeconst = 0.002;  ///< contact solref time constant (>= 2 timesteps)
  double weld_timeconst = 0.01;      ///< drag weld, 5x softer than contacts: it cannot push through
  double gravity = 0.0;              ///< along -z, normalized units / s^2 (0: none)
  double mass = 1.0;                 ///< moving part mass; inertia of a solid sphere of its radius
  int pieces_per_body = 16;          ///< pieces grouped into bodies so broadphase prunes far groups
  bool mocap = true;                 ///< add the target body and weld (dynamic replay)
  /// MuJoCo's contact buffer and constraint rows (<size nconmax njmax>); 0: sized from the
  /// piece counts. Only a starting size: replay grows either when a pose needs more.
  int nconmax = 0, njmax = 0;
};

struct MjcfScene {
  std::string xml;
  int static_geoms = 0, moving_geoms = 0;
  int static_bodies = 0, moving_bodies = 0;
  int nconmax = 0, njmax = 0;
};

/// `start` is the moving part's normalized pose (its free joint's qpos0 and the target's pose);
/// `moving_radius` its bounding radius about its frame origin (for the inertia).
MjcfScene make_mjcf(const std::vector<ConvexPiece>& static_pieces,
                    const std::vector<ConvexPiece>& moving_pieces, const Pose& start,
                    double moving_radius, const MjcfConfig& config, const std::string& comment);

/// The same model with another contact buffer and constraint row count (the <size> element that
/// make_mjcf wrote is replaced). Throws SimError when `xml` has none.
std::string resize_mjcf(const std::string& xml, int nconmax, int njmax);

}  // namespace cmg::sim
