// The library version, set by CMake from the project version.
#include "toho/toho.hpp"

namespace toho {

const char* version() { return TOHO_VERSION; }

}  // namespace toho
