#pragma once
// One exception type for every user-facing input or parameter error. The message names the file,
// key or value at fault so the CLI can print it as is and exit non-zero.
#include <cstdio>
#include <stdexcept>
#include <string>

namespace cmg {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// A number as a message shows it: shortest form ("1e-12", "0.01", "1e+300"), not to_string's
/// fixed six decimals ("0.000000").
inline std::string message_number(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

}  // namespace cmg
