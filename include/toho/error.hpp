#pragma once
// The one exception type of the library: every failure (a Vulkan call, a bad argument, a bad
// file) becomes a toho::Error whose message names what failed and where.
#include <stdexcept>
#include <string>

namespace toho {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace toho
