#include "planner/search/subdivision_sampler.h"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>

namespace cmg {

SubdivisionSampler::SubdivisionSampler(const ChartBounds& b) {
  const Eigen::Vector3d c = 0.5 * (b.lo + b.hi);
  centers_ = {static_cast<float>(c.x()), static_cast<float>(c.y()), static_cast<float>(c.z()),
              0.0f, 0.0f, 0.0f};
  side_ << b.hi.x() - b.lo.x(), b.hi.y() - b.lo.y(), b.hi.z() - b.lo.z(), 2 * M_PI, M_PI, 2 * M_PI;
}

Config SubdivisionSampler::center(std::size_t i) const {
  Config q;
  for (int a = 0; a < 6; ++a) q[a] = centers_[6 * i + a];
  return q;
}

bool SubdivisionSampler::refine(const std::function<bool(const Config&, double)>& near, int threads,
                                const std::function<bool()>& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  int axis = 0;
  for (int a = 1; a < 6; ++a)
    if (side_[a] > side_[axis]) axis = a;
  Eigen::Matrix<double, 6, 1> child_side = side_;
  child_side[axis] *= 0.5;
  const double half_diagonal = 0.5 * child_side.norm();
  const std::size_t n = size();

  // Fixed chunks, each filling its own list, concatenated in chunk order: deterministic.
  const std::size_t chunk = 4096;
  const std::size_t chunks = (n + chunk - 1) / chunk;
  std::vector<std::vector<float>> kept(chunks);
  const int nthreads = threads > 0 ? threads : omp_get_max_threads();
  // A level of 14M boxes takes 15 s: long enough to overrun the time limit or keep Ctrl-C waiting.
  std::atomic<bool> stopped{false};
#pragma omp parallel for schedule(dynamic, 1) num_threads(nthreads)
  for (std::size_t c = 0; c < chunks; ++c) {
    if (stopped.load(std::memory_order_relaxed)) continue;
    if (stop && stop()) {
      stopped.store(true, std::memory_order_relaxed);
      continue;
    }
    std::vector<float>& out = kept[c];
    const std::size_t end = std::min(n, (c + 1) * chunk);
    for (std::size_t i = c * chunk; i < end; ++i) {
      for (int sign = -1; sign <= 1; sign += 2) {
        Config q = center(i);
        q[axis] += sign * 0.25 * side_[axis];
        // Centres with pitch beyond +-pi/2 never arise (the root pitch range is exactly pi).
        if (near(q, half_diagonal))
          for (int a = 0; a < 6; ++a) out.push_back(static_cast<float>(q[a]));
      }
    }
  }
  if (stopped) return false;
  std::size_t total = 0;
  for (const auto& k : kept) total += k.size();
  SubdivisionLevelStats stats;
  stats.level = level() + 1;
  stats.axis = axis;
  stats.tested = 2 * n;
  if (total == 0) {
    stats.kept = n;
    stats.diagonal = diagonal();
    stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    levels_.push_back(stats);
    return false;
  }
  std::vector<float> next;
  next.reserve(total);
  for (const auto& k : kept) next.insert(next.end(), k.begin(), k.end());
  centers_.swap(next);
  side_ = child_side;
  stats.kept = size();
  stats.diagonal = diagonal();
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  levels_.push_back(stats);
  return true;
}

Config SubdivisionSampler::sample(std::mt19937_64& rng, Measure measure) const {
  const std::size_t n = size();
  const double half_pitch = 0.5 * side_[4];
  for (;;) {
    const std::size_t i =
        std::min<std::size_t>(n - 1, static_cast<std::size_t>(uniform01(rng) * n));
    Config q = center(i);
    if (measure == Measure::kChart) {
      for (int a = 0; a < 6; ++a) q[a] += (uniform01(rng) - 0.5) * side_[a];
      return canonical(q);
    }
    // R = Rz(yaw) Ry(pitch) Rx(roll) has Haar density cos(pitch): box i's share is proportional
    // to sin(hi) - sin(lo) = 2 cos(centre) sin(half) <= 2 sin(half). Rejection against that bound
    // draws boxes in proportion to it; inverting sin gives the cos density inside the box.
    // Pitch ranges stay inside [-pi/2, pi/2] (the root's is exactly that), so cos >= 0.
    const double lo = std::sin(q[4] - half_pitch), hi = std::sin(q[4] + half_pitch);
    if (uniform01(rng) * 2.0 * std::sin(half_pitch) > hi - lo) continue;
    for (int a = 0; a < 6; ++a)
      if (a != 4) q[a] += (uniform01(rng) - 0.5) * side_[a];
    q[4] = std::asin(std::clamp(lo + uniform01(rng) * (hi - lo), -1.0, 1.0));
    return canonical(q);
  }
}

}  // namespace cmg
