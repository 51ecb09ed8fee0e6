#include "cli/backend_choice.hpp"

#include "cli/commands.hpp"

namespace toho::cli {

const std::string& checked_backend_kind(const std::string& kind, const std::string& flag) {
  if (kind != "vulkan" && kind != "cpu" && kind != "auto") {
    throw UsageError(flag + " must be vulkan, cpu or auto, not '" + kind + "'");
  }
  return kind;
}

ChosenBackend choose_backend(const std::string& kind, const std::string& device_selector) {
  ChosenBackend c;
  if (kind != "cpu") {
    ContextOptions options;
    options.device_selector = device_selector;
    try {
      c.context = Context::create(options);
    } catch (const Error& e) {
      if (kind == "vulkan") throw;
      c.note = std::string("no Vulkan device (") + e.what() + "): using the cpu backend";
    }
    if (c.context && (kind == "vulkan" || c.context->caps().is_gpu())) {
      c.backend = make_vulkan_backend(*c.context);
      c.note = "backend: vulkan on " + c.context->caps().name;
    } else if (c.context) {
      c.note = "backend: cpu (no GPU; the Vulkan device is " + c.context->caps().name + ", slower than Eigen here)";
      c.context.reset();
    }
  }
  if (!c.backend) {
    c.backend = make_cpu_backend();
    if (c.note.empty()) c.note = "backend: cpu";
  }
  return c;
}

}  // namespace toho::cli
