#pragma once
// Ctrl-C for the long-running commands: while an InterruptScope lives, SIGINT and SIGTERM set a
// flag that the planners, the replay and the bench runner poll, so they stop cleanly and still
// write their reports; the default actions come back when it ends.
#include <atomic>

namespace cmg::app {

class InterruptScope {
 public:
  InterruptScope();  ///< clears the flag and installs the handlers
  ~InterruptScope();
  InterruptScope(const InterruptScope&) = delete;
  InterruptScope& operator=(const InterruptScope&) = delete;

  /// The flag itself exists before and after a scope (one per process), so a stage can be handed
  /// it before the scope that arms it begins.
  static const std::atomic<bool>* flag();
  bool interrupted() const { return flag()->load(); }
};

}  // namespace cmg::app
