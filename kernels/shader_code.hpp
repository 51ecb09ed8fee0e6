#pragma once
// One compute shader compiled to SPIR-V at build time and embedded in the library.
#include <cstddef>
#include <cstdint>

namespace toho::kernels {

struct ShaderCode {
  const char* name;
  const uint32_t* words;
  size_t word_count;
};

}  // namespace toho::kernels
