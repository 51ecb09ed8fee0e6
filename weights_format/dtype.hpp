#pragma once
// Element types a weights file may store, and their conversion to the fp32 the backends use.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>

namespace toho::weights {

enum class DType { f32, f16, bf16 };

// "F32", "F16", "BF16" (safetensors spelling); nullopt for anything else.
std::optional<DType> parse_dtype(std::string_view name);
const char* dtype_name(DType dtype);
size_t dtype_size(DType dtype);

float f16_to_f32(uint16_t bits);
float bf16_to_f32(uint16_t bits);
// Round to nearest even; NaN stays NaN, overflow becomes infinity.
uint16_t f32_to_f16(float value);
uint16_t f32_to_bf16(float value);

// Little-endian `bytes` of `dtype` to fp32; bytes.size() must be out.size() * dtype_size.
// Reads with memcpy, so the bytes need no alignment.
void decode_to_f32(DType dtype, std::span<const std::byte> bytes, std::span<float> out);
// fp32 to little-endian bytes of `dtype`.
void encode_from_f32(DType dtype, std::span<const float> values, std::span<std::byte> out);

}  // namespace toho::weights
