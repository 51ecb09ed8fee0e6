#pragma once
// --backend vulkan|cpu|auto and --device, as every command that runs the model reads them.
#include <memory>
#include <string>

#include "toho/toho.hpp"

namespace toho::cli {

struct ChosenBackend {
  std::unique_ptr<Context> context;  // null for the cpu backend
  std::unique_ptr<Backend> backend;
  std::string note;  // which one and why, for the command's log
};

// --backend's value checked: vulkan, cpu or auto; else a UsageError naming `flag`.
const std::string& checked_backend_kind(const std::string& kind, const std::string& flag);

// auto takes a GPU if there is one, else the cpu backend (Eigen beats lavapipe on a CPU);
// vulkan insists (its errors propagate); cpu never opens Vulkan.
ChosenBackend choose_backend(const std::string& kind, const std::string& device_selector);

}  // namespace toho::cli
