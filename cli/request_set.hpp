#pragma once
// The requests of one `toho generate` run: every line read and checked before any work, held
// small (a spec per line, shared by its variations), and each made into a full GenerateRequest
// only when its window of the run comes up, so that memory does not grow with the request
// count (docs/BATCH.md, "Memory").
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cli/request_spec.hpp"
#include "cli/start_pose.hpp"
#include "toho/toho.hpp"

namespace toho::cli {

// A requests line (or the flags alone) as read and checked: its spec, where it came from, and
// what reading it loaded or worked out.
struct RequestLine {
  RequestSpec spec;
  std::string where;  // "FILE:LINE", or "the command line"
  std::shared_ptr<const ObjectShape> object;
  std::array<float, 3> start_translation{};  // given, or standing the body on the ground
  std::optional<SupportBox> support;         // the exported scene's box under the object (support auto)
};

// One request of the run: a line's variation, and its output file stem.
struct RequestEntry {
  std::shared_ptr<const RequestLine> line;
  uint32_t variation = 0;
  std::string name;
  uint64_t id() const { return line->spec.id.value_or(0); }
};

// A request made whole, for the Generator and the exports.
struct CliRequest {
  GenerateRequest request;
  uint64_t id = 0;
  uint32_t variation = 0;
  std::string name;                   // output file stem
  double fps = 30.0;                  // the npz's mocap_frame_rate
  std::string understood;             // the request as understood, as JSON (the echo)
  std::string where;                  // the input it came from: "FILE:LINE" or "the command line"
  std::optional<SupportBox> support;  // the exported scene's box under the object (--support auto)
};

// The requests of one run: from `defaults` alone, or one per line of `jsonl_path` ("-": standard
// input) with the line's keys over the defaults; each repeated for its variations, named
// request_{id}[_v{variation}]; a line naming no task gets the model's first. Objects and start poses are loaded once
// per distinct source. Errors name the line and key. More than `max_requests` (lines, or requests once variations are
// counted) is refused as the line past it is read.
std::vector<RequestEntry> read_requests(const RequestSpec& defaults, const std::string& jsonl_path,
                                        const ModelManifest& manifest, const BodyModel& body, uint64_t max_requests,
                                        StartPoses& poses);

// --object and "object": a built-in name (mug, ...) or a mesh / point-cloud file, scaled.
std::shared_ptr<const ObjectShape> load_object_source(const std::string& source, float scale);

// The request in full: its τ schedules, its pose, its latent stream and its echo.
CliRequest make_request(const RequestEntry& entry);

// --name: each request's output stem from a template of {id}, {variation}, {task} and {seed}
// (other braces are an error naming the template). The names must be usable file names.
void apply_name_template(const std::string& name_template, std::vector<RequestEntry>& requests);
// Two requests with one name would overwrite each other's files: an error naming both ids.
void check_unique_names(const std::vector<RequestEntry>& requests);

// The requests one run takes (times the shard count with --shard K/N: a shard takes its part).
inline constexpr uint64_t kMaxRequestsPerRun = 100000;

}  // namespace toho::cli
