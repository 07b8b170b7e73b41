#pragma once
// One exception type for every user-facing input or parameter error. The message names the file,
// key or value at fault so the CLI can print it as is and exit non-zero.
#include <stdexcept>
#include <string>

namespace cmg {

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace cmg
