#pragma once
// Signed distance field of a triangle mesh sampled on a regular grid (positive outside, negative
// inside), with trilinear value and central-difference gradient.
//
// Error bound (guaranteed by construction, see docs/sdf.md):
//  * nodes whose true |d| <= band (band_voxels * spacing): exact point-to-triangle distance
//    (to float32 rounding);
//  * all other nodes: |value - d| <= sqrt(3)/2 * spacing (less than one voxel).
// Sign: majority vote of ray-parity along the three grid axes, which survives small holes and a
// few non-manifold edges; or, for meshes that are not one closed surface (config.sign, set from
// the mesh's repair report), the generalized winding number (inside iff >= 1/2).
// Outside the grid box, value(p) = value(clamp(p)) + |p - clamp(p)| (an upper bound of the true
// distance; the box is padded so outside points are always far from the surface).
#include <Eigen/Core>
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "models/mesh.h"

namespace cmg {

struct SdfGridConfig {
  int resolution = 240;       ///< nodes along the longest axis of the padded box
  double padding = 0.1;       ///< absolute padding around the mesh's bounding box (mesh units)
  int band_voxels = 3;        ///< exact-distance band half-width, in voxels
  int threads = 0;            ///< 0 = all cores (OpenMP default)
  /// Inside test: ray parity for closed, non-overlapping surfaces (the mesh's MeshReport::sign);
  /// the winding number otherwise. Not a user option: it follows from the mesh.
  SignMethod sign = SignMethod::ray_parity;
};

struct SdfBuildStats {
  double seconds = 0.0;         ///< total wall time of build() (or load() on a cache hit)
  double band_seconds = 0.0;    ///< exact band
  double sign_seconds = 0.0;    ///< sign pass (ray parity or winding number)
  double far_seconds = 0.0;     ///< distance transform outside the band
  std::size_t band_nodes = 0;   ///< nodes with exact distance
  std::size_t sign_disagreements = 0;  ///< nodes where the three axis votes were not unanimous
  SignMethod sign = SignMethod::ray_parity;  ///< how the sign was decided
  std::size_t winding_evaluations = 0;  ///< nodes whose winding number was evaluated exactly
  bool cache_hit = false;
  std::string cache_file;       ///< empty when no cache was used
};

class SdfGrid {
 public:
  SdfGrid() = default;

  /// Builds the grid of `mesh` in parallel. Throws InputError for an empty mesh or bad config
  /// (resolution < 8 or > 1024, negative padding, band_voxels < 1). `stop` (may be null) is
  /// polled at least once per node row or layer of every pass (Ctrl-C); once it is set the
  /// rest is skipped and Interrupted (models/stop_flag.h) is thrown: no partial grid is returned.
  static SdfGrid build(const Mesh& mesh, const SdfGridConfig& config, SdfBuildStats* stats = nullptr,
                       const std::atomic<bool>* stop = nullptr);

  /// Like build(), but first looks in `cache_dir` for a grid keyed by the mesh content (vertex
  /// and index bytes) and the config; writes one there (atomically) after a build. An unreadable
  /// or mismatching cache file is rebuilt, never trusted. An interrupted build writes nothing.
  static SdfGrid build_cached(const Mesh& mesh, const SdfGridConfig& config,
                              const std::filesystem::path& cache_dir, SdfBuildStats* stats = nullptr,
                              const std::atomic<bool>* stop = nullptr);

  /// Binary file I/O (little-endian, versioned header). save() is atomic (temp + rename).
  void save(const std::filesystem::path& file) const;
  static SdfGrid load(const std::filesystem::path& file);  ///< throws InputError when corrupt

  /// Trilinear interpolation of the node values.
  float value(const Eigen::Vector3f& p) const;
  /// Value and the gradient of the trilinear interpolant... see gradient().
  float value_and_gradient(const Eigen::Vector3f& p, Eigen::Vector3f& gradient) const;
  /// Central-difference gradient: (value(p + h e_i) - value(p - h e_i)) / 2h with h = spacing/2.
  Eigen::Vector3f gradient(const Eigen::Vector3f& p) const;

  /// Node access (i fastest, then j, then k).
  float node(int i, int j, int k) const { return data_[index(i, j, k)]; }
  Eigen::Vector3d node_position(int i, int j, int k) const {
    return origin_.cast<double>() + spacing_ * Eigen::Vector3d(i, j, k);
  }
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k) * dims_[1] + j) * dims_[0] + i;
  }

  const Eigen::Vector3i& dims() const { return dims_; }
  const Eigen::Vector3f& origin() const { return origin_; }
  double spacing() const { return spacing_; }
  double band() const { return band_; }       ///< exact band half-width, mesh units
  /// Upper bound of the trilinear interpolant's gradient norm, measured on this grid's nodes:
  /// sqrt(3) * max |difference of axis neighbours| / spacing. Used for rigorous skip bounds.
  double lipschitz() const { return lipschitz_; }
  /// Guaranteed |node value - true distance| outside the exact band.
  double far_error_bound() const { return 0.8660254037844386 * spacing_; }
  const std::vector<float>& data() const { return data_; }
  std::size_t memory_bytes() const { return data_.size() * sizeof(float); }

 private:
  Eigen::Vector3i dims_ = Eigen::Vector3i::Zero();
  Eigen::Vector3f origin_ = Eigen::Vector3f::Zero();
  double spacing_ = 0.0;
  double band_ = 0.0;
  double lipschitz_ = 0.0;
  float inv_spacing_ = 0.0f;
  std::vector<float> data_;
};

/// Exact unsigned distance from p to triangle (a, b, c) and the closest point (Ericson's method).
double point_triangle_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                               const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                               Eigen::Vector3d* closest = nullptr);

/// Brute-force reference: unsigned distance from p to the mesh (loops over every triangle).
double brute_force_distance(const Mesh& mesh, const Eigen::Vector3d& p);

/// Generalized winding number of p with respect to the mesh (about 1 inside, 0 outside).
double winding_number(const Mesh& mesh, const Eigen::Vector3d& p);

}  // namespace cmg
