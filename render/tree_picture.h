#pragma once
// A picture of an explored search tree (`cmg plan --tree` writes it next to the tree file): the
// static part and the moving part at its start seen along three axes, with the position of the
// moving part's centroid at every node coloured by insertion order, so a stalled search shows
// where it went and where it stopped going. Plain software rasterization: no GL needed.
#include <Eigen/Core>
#include <filesystem>
#include <vector>

#include "models/mesh.h"
#include "models/pose.h"
#include "models/problem.h"
#include "planner/geometry/configuration.h"
#include "render/image.h"

namespace cmg {

struct TreePictureConfig {
  int panel_size = 480;  ///< pixels, each of the three square views
};

/// `static_world`: the static part in the world frame; `moving`: the moving mesh in its own
/// frame; `nodes`: each node's pose of that frame in the world, in insertion order (the first is
/// the start); `goal`: the goal pose. Views: top (x-y), front (x-z), side (y-z).
RgbImage draw_tree_picture(const Mesh& static_world, const Mesh& moving,
                           const std::vector<Pose>& nodes, const Pose& goal,
                           const TreePictureConfig& config = {});

/// The picture of a search tree (nodes: normalized chart configurations, as PlanResult::tree
/// holds them) of `problem`, written as PNG.
void write_tree_picture(const Problem& problem, const Normalization& normalization,
                        const std::vector<Config>& tree, const std::filesystem::path& file);

}  // namespace cmg
