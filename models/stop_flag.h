#pragma once
// The stop flag long-running stages poll (Ctrl-C: app/interrupt.h sets it).
#include <atomic>

namespace cmg {

/// True once `flag` is set; a null flag never stops anything.
inline bool stop_requested(const std::atomic<bool>* flag) {
  return flag != nullptr && flag->load(std::memory_order_relaxed);
}

}  // namespace cmg
