#pragma once
// A DeviceCaps record as JSON, for `toho devices --json` and the benchmarks.
#include <nlohmann/json.hpp>

#include "toho/device_caps.hpp"

namespace toho::cli {

nlohmann::json device_json(const DeviceCaps& caps);

}  // namespace toho::cli
