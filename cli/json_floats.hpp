#pragma once
// A JSON list of numbers read into floats, for request keys and start-pose files alike.
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <string>

#include "weights_format/bounded_json.hpp"

namespace toho::cli {

// Up to N numbers (exactly N unless min_count says fewer) into `out`, each finite as the float
// it is stored as; anything else throws Failure (UsageError for a request key, toho::Error for
// a file's contents) starting with `at`.
template <typename Failure, size_t N>
void read_floats(const nlohmann::json& value, const std::string& at, std::array<float, N>& out, size_t min_count = N) {
  if (!value.is_array() || value.size() < min_count || value.size() > N) {
    throw Failure(at + " must be a list of " + (min_count == N ? std::to_string(N) : "up to " + std::to_string(N)) +
                  " numbers, not " + weights::json_excerpt(value));
  }
  for (size_t i = 0; i < value.size(); ++i) {
    // Finite as the float it is stored as: 1e39 is a finite double but an infinite float.
    const double number = value[i].is_number() ? value[i].get<double>() : NAN;
    if (!std::isfinite(static_cast<float>(number))) {
      throw Failure(at + "[" + std::to_string(i) + "] is not a finite number" +
                    (std::isfinite(number) ? std::string(" as a 32-bit float (over 3.4e38)") : std::string()));
    }
    out[i] = value[i].get<float>();
  }
}

}  // namespace toho::cli
