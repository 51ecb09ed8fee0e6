#include "weights_format/dtype.hpp"

#include <bit>
#include <cmath>
#include <cstring>

#include "toho/error.hpp"

namespace toho::weights {

static_assert(std::endian::native == std::endian::little,
              "toho-weights files are little-endian; so is every host we build for");

std::optional<DType> parse_dtype(std::string_view name) {
  if (name == "F32") return DType::f32;
  if (name == "F16") return DType::f16;
  if (name == "BF16") return DType::bf16;
  return std::nullopt;
}

const char* dtype_name(DType dtype) {
  switch (dtype) {
    case DType::f32:
      return "F32";
    case DType::f16:
      return "F16";
    case DType::bf16:
      return "BF16";
  }
  return "?";
}

size_t dtype_size(DType dtype) { return dtype == DType::f32 ? 4 : 2; }

float f16_to_f32(uint16_t h) {
  const uint32_t sign = uint32_t{h & 0x8000u} << 16;
  const uint32_t exponent = (h >> 10) & 0x1f;
  const uint32_t mantissa = h & 0x3ff;
  if (exponent == 0) {
    // Zero or subnormal: mantissa * 2^-24, exact in fp32.
    const float magnitude = std::ldexp(static_cast<float>(mantissa), -24);
    return sign ? -magnitude : magnitude;
  }
  uint32_t bits = 0;
  if (exponent == 0x1f) {
    bits = sign | 0x7f800000u | (mantissa << 13);  // inf or NaN
  } else {
    bits = sign | ((exponent + 112) << 23) | (mantissa << 13);
  }
  return std::bit_cast<float>(bits);
}

float bf16_to_f32(uint16_t bits) { return std::bit_cast<float>(uint32_t{bits} << 16); }

uint16_t f32_to_bf16(float value) {
  const uint32_t bits = std::bit_cast<uint32_t>(value);
  if (std::isnan(value)) return static_cast<uint16_t>((bits >> 16) | 0x40);  // keep it a (quiet) NaN
  const uint32_t rounding = 0x7fff + ((bits >> 16) & 1);
  return static_cast<uint16_t>((bits + rounding) >> 16);
}

uint16_t f32_to_f16(float value) {
  const uint32_t bits = std::bit_cast<uint32_t>(value);
  const uint16_t sign = static_cast<uint16_t>((bits >> 16) & 0x8000);
  const float magnitude = std::fabs(value);
  if (std::isnan(value)) return static_cast<uint16_t>(sign | 0x7e00);
  if (magnitude >= 65520.0f) return static_cast<uint16_t>(sign | 0x7c00);  // rounds to infinity
  if (magnitude < 6.103515625e-05f) {
    // Subnormal (or zero): units of 2^-24, rounded to nearest even by rint.
    return static_cast<uint16_t>(sign | static_cast<uint16_t>(std::nearbyint(magnitude * 16777216.0f)));
  }
  const uint32_t m = std::bit_cast<uint32_t>(magnitude);
  const uint32_t exponent = (m >> 23) - 112;
  uint32_t half = (exponent << 10) | ((m >> 13) & 0x3ff);
  const uint32_t remainder = m & 0x1fff;
  if (remainder > 0x1000 || (remainder == 0x1000 && (half & 1))) ++half;  // carries into the exponent correctly
  return static_cast<uint16_t>(sign | half);
}

void decode_to_f32(DType dtype, std::span<const std::byte> bytes, std::span<float> out) {
  if (bytes.size() != out.size() * dtype_size(dtype)) {
    throw Error("decode_to_f32: " + std::to_string(bytes.size()) + " bytes of " + dtype_name(dtype) + " for " +
                std::to_string(out.size()) + " values");
  }
  if (dtype == DType::f32) {
    std::memcpy(out.data(), bytes.data(), bytes.size());
    return;
  }
  for (size_t i = 0; i < out.size(); ++i) {
    uint16_t h = 0;
    std::memcpy(&h, bytes.data() + 2 * i, 2);
    out[i] = dtype == DType::f16 ? f16_to_f32(h) : bf16_to_f32(h);
  }
}

void encode_from_f32(DType dtype, std::span<const float> values, std::span<std::byte> out) {
  if (out.size() != values.size() * dtype_size(dtype)) {
    throw Error("encode_from_f32: " + std::to_string(out.size()) + " bytes of " + dtype_name(dtype) + " for " +
                std::to_string(values.size()) + " values");
  }
  if (dtype == DType::f32) {
    std::memcpy(out.data(), values.data(), out.size());
    return;
  }
  for (size_t i = 0; i < values.size(); ++i) {
    const uint16_t h = dtype == DType::f16 ? f32_to_f16(values[i]) : f32_to_bf16(values[i]);
    std::memcpy(out.data() + 2 * i, &h, 2);
  }
}

}  // namespace toho::weights
