#pragma once
// What every benchmark's command line shares: comma-separated lists and the backend by name.
#include <fstream>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "toho/toho.hpp"

namespace toho::bench {

// "1,64,1024": positive integers below 10^7; throws toho::Error "<bench>: <flag> ...".
inline std::vector<uint32_t> parse_counts(const std::string& text, const std::string& bench, const char* flag) {
  std::vector<uint32_t> values;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) {
    if (item.empty() || item.find_first_not_of("0123456789") != std::string::npos || item.size() > 7 ||
        std::stoul(item) == 0) {
      throw Error(bench + ": " + flag + " must be a list of positive integers, not '" + text + "'");
    }
    values.push_back(static_cast<uint32_t>(std::stoul(item)));
  }
  if (values.empty()) throw Error(bench + ": " + flag + " is empty");
  return values;
}

inline std::vector<std::string> parse_names(const std::string& text) {
  std::vector<std::string> names;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) names.push_back(item);
  return names;
}

// "cpu" or "vulkan" (on a Context made on first use and kept in `context`).
inline std::unique_ptr<Backend> make_backend(const std::string& name, std::unique_ptr<Context>& context,
                                             const std::string& bench) {
  if (name == "cpu") return make_cpu_backend();
  if (name == "vulkan") {
    if (!context) context = Context::create();
    return make_vulkan_backend(*context);
  }
  throw Error(bench + ": unknown backend '" + name + "' (cpu, vulkan)");
}

// The host CPU as /proc/cpuinfo names it, with its widest vector extension: lavapipe's and
// Eigen's speed depend on it, and the machine changes between runs (AVX-512 on one, AVX2 on
// another), so every bench JSON records it.
inline std::string host_cpu() {
  std::ifstream info("/proc/cpuinfo");
  std::string line, name = "unknown", flags;
  while (std::getline(info, line)) {
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    const std::string key = line.substr(0, line.find_last_not_of(" \t", colon - 1) + 1);
    if (key == "model name" && name == "unknown") name = line.substr(line.find_first_not_of(' ', colon + 1));
    if (key == "flags" && flags.empty()) flags = " " + line.substr(colon + 1) + " ";
  }
  const char* widest = flags.find(" avx512f ") != std::string::npos ? "AVX-512"
                       : flags.find(" avx2 ") != std::string::npos  ? "AVX2"
                                                                    : "no AVX2";
  return name + " (" + widest + ")";
}

}  // namespace toho::bench
