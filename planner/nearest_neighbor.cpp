#include "planner/nearest_neighbor.h"

#include <cmath>
#include <limits>

namespace cmg {

void NearestNeighbors::clear() {
  for (auto& v : x_) v.clear();
}

void NearestNeighbors::add(const Config& q) {
  for (int a = 0; a < 6; ++a) x_[a].push_back(q[a]);
}

void NearestNeighbors::rebuild(const std::vector<Config>& points) {
  clear();
  for (auto& v : x_) v.reserve(points.size());
  for (const auto& p : points) add(p);
}

int NearestNeighbors::nearest(const Config& q) const {
  const std::size_t n = size();
  if (n == 0) return -1;
  constexpr double kTwoPi = 2.0 * M_PI;
  double best = std::numeric_limits<double>::infinity();
  std::size_t best_i = 0;
  const double* xs = x_[0].data();
  const double* ys = x_[1].data();
  const double* zs = x_[2].data();
  const double* rs = x_[3].data();
  const double* ps = x_[4].data();
  const double* ws = x_[5].data();
  for (std::size_t i = 0; i < n; ++i) {
    const double dx = xs[i] - q[0], dy = ys[i] - q[1], dz = zs[i] - q[2];
    double dr = std::abs(rs[i] - q[3]), dp = std::abs(ps[i] - q[4]), dw = std::abs(ws[i] - q[5]);
    dr = std::min(dr, kTwoPi - dr);
    dp = std::min(dp, kTwoPi - dp);
    dw = std::min(dw, kTwoPi - dw);
    const double d = dx * dx + dy * dy + dz * dz + dr * dr + dp * dp + dw * dw;
    if (d < best) {
      best = d;
      best_i = i;
    }
  }
  return static_cast<int>(best_i);
}

}  // namespace cmg
