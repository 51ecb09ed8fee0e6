// The `toho` executable: dispatches to a subcommand and turns every error into one line on
// stderr and a non-zero exit status.
#include <iostream>
#include <string>
#include <vector>

#include "cli/commands.hpp"
#include "toho/toho.hpp"

namespace {

constexpr const char* kHelp =
    "usage: toho <command> [options]\n"
    "\n"
    "commands:\n"
    "  generate   the main job: human-object interaction motions as .glb, .npz and .json\n"
    "  upsample   a motion toho made, at another frame rate or τ schedule (bit-identical where it had frames)\n"
    "  devices    list the Vulkan devices and the one toho picks\n"
    "  selftest   check the linear kernel on a device against the cpu backend\n"
    "  init-weights  write a model file with seeded random weights\n"
    "  info       validate a model file (or the embedded default model) and describe it\n"
    "  body       describe a body model; write its skinned mesh (--obj) or the model (--npz)\n"
    "  object     describe an object; write its mesh and surface points (--npz)\n"
    "\n"
    "  toho <command> --help   help for one command\n"
    "  toho --version          print the version\n"
    "\n"
    "environment: TOHO_DEVICE (device index or name substring), TOHO_VALIDATION=1 (Vulkan validation)\n";

bool wants_help(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") return true;
  }
  return false;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace toho::cli;
  const std::vector<std::string> all(argv + 1, argv + argc);
  if (all.empty()) {
    std::cerr << kHelp;
    return 2;
  }
  const std::string command = all[0];
  const std::vector<std::string> args(all.begin() + 1, all.end());
  try {
    if (command == "--help" || command == "-h" || command == "help") {
      std::cout << kHelp;
      return 0;
    }
    if (command == "--version") {
      std::cout << "toho " << toho::version() << "\n";
      return 0;
    }
    if (command == "devices") {
      if (wants_help(args)) return std::cout << kDevicesHelp, 0;
      return devices_command(args);
    }
    if (command == "selftest") {
      if (wants_help(args)) return std::cout << kSelftestHelp, 0;
      return selftest_command(args);
    }
    if (command == "init-weights") {
      if (wants_help(args)) return std::cout << kInitWeightsHelp, 0;
      return init_weights_command(args);
    }
    if (command == "info") {
      if (wants_help(args)) return std::cout << kInfoHelp, 0;
      return info_command(args);
    }
    if (command == "generate") {
      if (wants_help(args)) return std::cout << kGenerateHelp, 0;
      return generate_command(args);
    }
    if (command == "upsample") {
      if (wants_help(args)) return std::cout << kUpsampleHelp, 0;
      return upsample_command(args);
    }
    if (command == "body") {
      if (wants_help(args)) return std::cout << kBodyHelp, 0;
      return body_command(args);
    }
    if (command == "object") {
      if (wants_help(args)) return std::cout << kObjectHelp, 0;
      return object_command(args);
    }
    throw UsageError("unknown command '" + command + "' (see toho --help)");
  } catch (const UsageError& e) {
    std::cerr << "toho: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << "toho: error: " << e.what() << "\n";
    return 1;
  }
}
