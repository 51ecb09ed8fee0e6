// `toho devices`: every Vulkan device with its capability record, and which one is picked.
#include <cstdio>
#include <cstdlib>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/device_json.hpp"
#include "cli/option_reader.hpp"
#include "toho/toho.hpp"

namespace toho::cli {

const char* const kDevicesHelp =
    "usage: toho devices [--json]\n"
    "  Lists every Vulkan device with its capability record and marks the one toho picks\n"
    "  (TOHO_DEVICE=<index or name substring> overrides the choice).\n"
    "  --json   print the list as JSON\n";

namespace {

std::string mebibytes(uint64_t bytes) { return std::to_string(bytes >> 20) + " MiB"; }

std::string yes_no(bool value) { return value ? "yes" : "no"; }

}  // namespace

int devices_command(const std::vector<std::string>& args) {
  bool json = false;
  OptionReader r("toho devices", args);
  while (r.next()) {
    if (r.is("--json")) {
      json = true;
    } else {
      r.unknown();
    }
  }
  const auto devices = list_devices();
  const char* env = std::getenv("TOHO_DEVICE");
  const std::string selector = env ? env : "";
  const size_t picked = select_device(devices, selector);
  if (json) {
    nlohmann::json out = nlohmann::json::array();
    for (size_t i = 0; i < devices.size(); ++i) {
      auto entry = device_json(devices[i]);
      entry["index"] = i;
      entry["selected"] = i == picked;
      out.push_back(entry);
    }
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  for (size_t i = 0; i < devices.size(); ++i) {
    const auto& d = devices[i];
    std::cout << (i == picked ? "* " : "  ") << i << ": " << d.name << " (" << to_string(d.type) << ", Vulkan "
              << d.api_version_string() << ", " << d.driver_name << ")\n"
              << "     subgroup " << d.subgroup_size << ", shared memory " << d.max_shared_memory_bytes
              << " B, workgroup " << d.max_workgroup_invocations << " invocations, push constants "
              << d.max_push_constants_bytes << " B\n"
              << "     fp16 storage " << yes_no(d.fp16_storage) << ", fp16 math " << yes_no(d.fp16_arithmetic)
              << ", int8 storage " << yes_no(d.int8_storage) << ", int8 math " << yes_no(d.int8_arithmetic)
              << ", unified memory " << yes_no(d.unified_memory) << "\n";
    for (size_t h = 0; h < d.heaps.size(); ++h) {
      std::cout << "     heap " << h << ": " << mebibytes(d.heaps[h].size_bytes)
                << (d.heaps[h].device_local ? ", device-local" : "")
                << (d.heaps[h].host_visible ? ", host-visible" : "") << "\n";
    }
  }
  std::cout << "picked: " << picked << " (" << devices[picked].name << ")"
            << (selector.empty() ? "" : " by TOHO_DEVICE=" + selector) << "\n";
  return 0;
}

}  // namespace toho::cli
