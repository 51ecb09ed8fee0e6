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
    "  toho <command> --help   help for one command (or toho help <command>)\n"
    "  toho --version          print the version\n"
    "\n"
    "environment: TOHO_DEVICE (device index or name substring), TOHO_VALIDATION=1 (Vulkan validation)\n";

bool wants_help(const std::vector<std::string>& args) {
  for (const auto& a : args) {
    if (a == "--help" || a == "-h") return true;
  }
  return false;
}

struct Command {
  const char* name;
  const char* help;
  int (*run)(const std::vector<std::string>&);
};

const Command* find_command(const std::string& name) {
  using namespace toho::cli;
  static const Command commands[] = {
      {"devices", kDevicesHelp, devices_command},
      {"selftest", kSelftestHelp, selftest_command},
      {"init-weights", kInitWeightsHelp, init_weights_command},
      {"info", kInfoHelp, info_command},
      {"generate", kGenerateHelp, generate_command},
      {"upsample", kUpsampleHelp, upsample_command},
      {"body", kBodyHelp, body_command},
      {"object", kObjectHelp, object_command},
  };
  for (const auto& c : commands) {
    if (name == c.name) return &c;
  }
  return nullptr;
}

// One prefix per message: a command's own ("toho generate: ...") or, when it has none, "toho: ".
std::string prefixed(const std::string& what, const char* kind) {
  if (what.rfind("toho ", 0) == 0 || what.rfind("toho:", 0) == 0) return what;
  return std::string("toho: ") + kind + what;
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
    if (command == "--help" || command == "-h" || (command == "help" && args.empty())) {
      std::cout << kHelp;
      return 0;
    }
    if (command == "help") {  // toho help COMMAND: that command's help
      const Command* c = find_command(args[0]);
      if (c == nullptr || args.size() > 1) {
        throw UsageError("help takes one command name, not '" + args[0] + "'" + (args.size() > 1 ? " ..." : "") +
                         " (see toho --help)");
      }
      std::cout << c->help;
      return 0;
    }
    if (command == "--version") {
      std::cout << "toho " << toho::version() << "\n";
      return 0;
    }
    if (const Command* c = find_command(command)) {
      if (wants_help(args)) return std::cout << c->help, 0;
      return c->run(args);
    }
    throw UsageError("unknown command '" + command + "' (see toho --help)");
  } catch (const UsageError& e) {
    std::cerr << prefixed(e.what(), "") << "\n";
    return 2;
  } catch (const std::exception& e) {
    std::cerr << prefixed(e.what(), "error: ") << "\n";
    return 1;
  }
}
