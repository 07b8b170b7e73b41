#pragma once
// Inline trilinear lookups into an SdfGrid for the oracle's hot loops (the SdfGrid member
// functions are out of line; these are the same formulas, kept in step by the oracle tests).
#include <Eigen/Core>
#include <algorithm>
#include <cmath>

#include "planner/geometry/sdf_grid.h"

namespace cmg {

/// Trilinear blend of the cell whose lowest corner is c (row stride sy, slice stride sz).
inline float trilinear_cell(const float* c, std::size_t sy, std::size_t sz, float fu, float fv,
                            float fw) {
  const float c00 = c[0] + fu * (c[1] - c[0]);
  const float c10 = c[sy] + fu * (c[sy + 1] - c[sy]);
  const float c01 = c[sz] + fu * (c[sz + 1] - c[sz]);
  const float c11 = c[sz + sy] + fu * (c[sz + sy + 1] - c[sz + sy]);
  const float c0 = c00 + fv * (c10 - c00);
  const float c1 = c01 + fv * (c11 - c01);
  return c0 + fw * (c1 - c0);
}

class GridLookup {
 public:
  explicit GridLookup(const SdfGrid& grid)
      : data_(grid.data().data()),
        nx_(grid.dims()[0]),
        ny_(grid.dims()[1]),
        nz_(grid.dims()[2]),
        sy_(grid.dims()[0]),
        sz_(static_cast<std::size_t>(grid.dims()[0]) * grid.dims()[1]),
        origin_(grid.origin()),
        h_(static_cast<float>(grid.spacing())),
        inv_h_(static_cast<float>(1.0 / grid.spacing())),
        max_u_(static_cast<float>(nx_ - 1)),
        max_v_(static_cast<float>(ny_ - 1)),
        max_w_(static_cast<float>(nz_ - 1)) {}

  /// Trilinear value; outside the box, value at the clamped point + distance to the box.
  inline float value(const Eigen::Vector3f& p) const {
    float u = (p.x() - origin_.x()) * inv_h_;
    float v = (p.y() - origin_.y()) * inv_h_;
    float w = (p.z() - origin_.z()) * inv_h_;
    float extra = 0.0f;
    if (!(u >= 0.0f && u <= max_u_ && v >= 0.0f && v <= max_v_ && w >= 0.0f && w <= max_w_)) {
      const float cu = std::clamp(u, 0.0f, max_u_), cv = std::clamp(v, 0.0f, max_v_),
                  cw = std::clamp(w, 0.0f, max_w_);
      extra = h_ * std::sqrt((u - cu) * (u - cu) + (v - cv) * (v - cv) + (w - cw) * (w - cw));
      u = cu;
      v = cv;
      w = cw;
    }
    const int i = std::min(static_cast<int>(u), nx_ - 2);
    const int j = std::min(static_cast<int>(v), ny_ - 2);
    const int k = std::min(static_cast<int>(w), nz_ - 2);
    const float fu = u - i, fv = v - j, fw = w - k;
    return trilinear_cell(data_ + (k * sz_ + j * sy_ + i), sy_, sz_, fu, fv, fw) + extra;
  }

  /// Value and the analytic gradient of the trilinear interpolant (outside: of the extension).
  inline float value_and_gradient(const Eigen::Vector3f& p, Eigen::Vector3f& g) const {
    float u = (p.x() - origin_.x()) * inv_h_;
    float v = (p.y() - origin_.y()) * inv_h_;
    float w = (p.z() - origin_.z()) * inv_h_;
    const float cu = std::clamp(u, 0.0f, max_u_), cv = std::clamp(v, 0.0f, max_v_),
                cw = std::clamp(w, 0.0f, max_w_);
    const Eigen::Vector3f out(u - cu, v - cv, w - cw);
    const float out_norm = out.norm();
    const int i = std::min(static_cast<int>(cu), nx_ - 2);
    const int j = std::min(static_cast<int>(cv), ny_ - 2);
    const int k = std::min(static_cast<int>(cw), nz_ - 2);
    const float fu = cu - i, fv = cv - j, fw = cw - k;
    const float* c = data_ + (k * sz_ + j * sy_ + i);
    const float c000 = c[0], c100 = c[1], c010 = c[sy_], c110 = c[sy_ + 1];
    const float c001 = c[sz_], c101 = c[sz_ + 1], c011 = c[sz_ + sy_], c111 = c[sz_ + sy_ + 1];
    const float c00 = c000 + fu * (c100 - c000), c10 = c010 + fu * (c110 - c010);
    const float c01 = c001 + fu * (c101 - c001), c11 = c011 + fu * (c111 - c011);
    const float c0 = c00 + fv * (c10 - c00), c1 = c01 + fv * (c11 - c01);
    const float gx0 = (c100 - c000) + fv * ((c110 - c010) - (c100 - c000));
    const float gx1 = (c101 - c001) + fv * ((c111 - c011) - (c101 - c001));
    g.x() = (gx0 + fw * (gx1 - gx0)) * inv_h_;
    g.y() = ((c10 - c00) + fw * ((c11 - c01) - (c10 - c00))) * inv_h_;
    g.z() = (c1 - c0) * inv_h_;
    if (out_norm > 0.0f) {
      // Outside the box only the outward distance term varies along clamped axes.
      for (int a = 0; a < 3; ++a)
        if (out[a] != 0.0f) g[a] = out[a] / out_norm;
      return c0 + fw * (c1 - c0) + h_ * out_norm;
    }
    return c0 + fw * (c1 - c0);
  }

 private:
  const float* data_;
  int nx_, ny_, nz_;
  std::size_t sy_, sz_;
  Eigen::Vector3f origin_;
  float h_, inv_h_;
  float max_u_, max_v_, max_w_;
};

}  // namespace cmg
