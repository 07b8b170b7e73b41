#pragma once
// Skips a test of the memory cap (RLIMIT_AS, `ulimit -v`) in an ASan or TSan build, whose shadow
// memory reserves terabytes of address space (models/sanitizer_build.h).
#include <gtest/gtest.h>

#include "models/sanitizer_build.h"

#define CMG_SKIP_IN_SHADOW_SANITIZER_BUILD()                                                     \
  if (::cmg::kShadowMemorySanitizer)                                                             \
  GTEST_SKIP() << "an ASan/TSan build cannot run under an address-space cap (its shadow memory " \
                  "reserves terabytes)"
