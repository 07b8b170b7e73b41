#pragma once
// The stop flag long-running stages poll (Ctrl-C: app/interrupt.h sets it).
#include <atomic>
#include <stdexcept>

namespace cmg {

/// True once `flag` is set; a null flag never stops anything.
inline bool stop_requested(const std::atomic<bool>* flag) {
  return flag != nullptr && flag->load(std::memory_order_relaxed);
}

/// Thrown by a stage that has no partial result worth keeping (an SDF grid build) when the flag
/// stopped it: nothing of it is returned or cached.
class Interrupted : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace cmg
