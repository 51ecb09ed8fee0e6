// libFuzzer target for one line of a requests file (docs/USAGE.md, "Requests files"), read as
// cli/request_set.cpp reads it: parse_bounded_json, one JSON object, the request table's
// readers (cli/request_fields.hpp), then each segment's schedule resolved and the request's
// echo built (cli/request_spec.hpp), as make_request does. Each step must succeed or raise a
// toho::Error or toho::cli::UsageError; a crash, a sanitizer report, another exception (a
// nlohmann type error, std::stod's), a hang or an allocation past -malloc_limit_mb is a finding.
// A start pose the line names is read as the CLI reads it (cli/start_pose.cpp): the presets,
// or a file that is not there (start_pose_json_fuzz fuzzes the JSON files' contents).
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>

#include "cli/commands.hpp"
#include "cli/request_fields.hpp"
#include "cli/request_spec.hpp"
#include "cli/start_pose.hpp"
#include "toho/error.hpp"
#include "weights_format/bounded_json.hpp"

namespace {

void fuzz_line(std::string_view text, toho::cli::StartPoses& poses) {
  using namespace toho::cli;
  const std::string where = "fuzz.jsonl:1";
  const nlohmann::json line = toho::weights::parse_bounded_json(text, where);
  if (!line.is_object()) return;  // request_set.cpp refuses it with a UsageError
  RequestSpec spec;
  spec.id = 0;
  apply_request_keys(line, spec, where, poses);
  if (!spec.start_pose) spec.start_pose = poses.get(spec.start_pose_source, spec.start_up).pose_6d;
  const ResolvedSegment a = resolve_segment(spec.approach, spec.fps, where + ": approach");
  const ResolvedSegment m = resolve_segment(spec.manipulation, spec.fps, where + ": manipulation");
  const ResolvedRequest resolved{.id = spec.id.value_or(0),
                                 .variation = spec.variation.value_or(0),
                                 .task = spec.task.empty() ? "fuzz" : spec.task,
                                 .start_translation = spec.start_translation.value_or(std::array<float, 3>{}),
                                 .approach = &a,
                                 .manipulation = &m};
  const std::string echo = request_echo(spec, resolved).dump();
  // The echo is a requests line itself (the .json export's "request", docs/USAGE.md): a line
  // that was read must read back from it, to the same schedules.
  try {
    RequestSpec again;
    apply_request_keys(toho::weights::parse_bounded_json(echo, where + " (echo)"), again, where + " (echo)", poses);
    const ResolvedSegment a2 = resolve_segment(again.approach, again.fps, where + ": approach (echo)");
    const ResolvedSegment m2 = resolve_segment(again.manipulation, again.fps, where + ": manipulation (echo)");
    if (a2.tau != a.tau || m2.tau != m.tau) throw std::runtime_error("the echo's schedules differ");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "the echo %s of an accepted line does not read back: %s\n", echo.c_str(), e.what());
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const toho::BodyModel body;  // StartPoses keeps it for .npz files, which the fuzzer never reads
  static toho::cli::StartPoses poses(body);
  try {
    fuzz_line(std::string_view(reinterpret_cast<const char*>(data), size), poses);
  } catch (const toho::Error&) {
  } catch (const toho::cli::UsageError&) {
  }
  return 0;
}
