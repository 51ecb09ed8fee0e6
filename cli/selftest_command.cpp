// `toho selftest`: the linear kernel on the picked device against the cpu backend.
#include <cstdio>
#include <iostream>

#include "cli/commands.hpp"
#include "cli/option_reader.hpp"
#include "toho/toho.hpp"

namespace toho::cli {

const char* const kSelftestHelp =
    "usage: toho selftest [--device SELECTOR] [--variant automatic|register_tile|shared_tile|all]\n"
    "  Runs the batched linear kernel on a Vulkan device and checks it against the cpu backend.\n"
    "  --device    device index or name substring (default: TOHO_DEVICE, else the best device)\n"
    "  --variant   which linear kernel to test; 'all' tests both (default: automatic)\n";

namespace {

std::vector<LinearVariant> parse_variants(const std::string& value) {
  if (value == "automatic") return {LinearVariant::automatic};
  if (value == "register_tile") return {LinearVariant::register_tile};
  if (value == "shared_tile") return {LinearVariant::shared_tile};
  if (value == "all") return {LinearVariant::register_tile, LinearVariant::shared_tile};
  throw UsageError("toho selftest: --variant must be automatic, register_tile, shared_tile or all, not '" + value +
                   "'");
}

}  // namespace

int selftest_command(const std::vector<std::string>& args) {
  ContextOptions options;
  std::vector<LinearVariant> variants{LinearVariant::automatic};
  OptionReader r("toho selftest", args);
  while (r.next()) {
    if (r.is("--device")) {
      options.device_selector = r.value();
    } else if (r.is("--variant")) {
      variants = parse_variants(r.value());
    } else {
      r.unknown();
    }
  }
  auto context = Context::create(options);
  bool all_passed = true;
  for (const auto variant : variants) {
    const auto report = run_linear_self_test(*context, variant);
    std::cout << "selftest: linear (" << report.variant << ") on " << report.device << "\n";
    for (const auto& c : report.cases) {
      std::printf("  %-4s %-72s error %.2e\n", c.passed ? "ok" : "FAIL", c.description.c_str(), c.max_error);
    }
    all_passed = all_passed && report.passed();
  }
  std::cout << (all_passed ? "selftest: passed" : "selftest: FAILED") << "\n";
  return all_passed ? 0 : 1;
}

}  // namespace toho::cli
