#include "app/interrupt.h"

#include <csignal>

namespace cmg::app {
namespace {

std::atomic<bool> g_interrupt{false};

extern "C" void on_interrupt(int) {
  g_interrupt = true;
}

}  // namespace

InterruptScope::InterruptScope() {
  g_interrupt = false;
  std::signal(SIGINT, on_interrupt);
  std::signal(SIGTERM, on_interrupt);
}

InterruptScope::~InterruptScope() {
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
}

const std::atomic<bool>* InterruptScope::flag() {
  return &g_interrupt;
}

}  // namespace cmg::app
