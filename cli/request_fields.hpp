#pragma once
// The one table of a request's fields (docs/USAGE.md, "Requests files"). Each row is a requests
// file key, the .json export's echo of it, and for most a `toho generate` flag. A flag's text
// is turned into its key's JSON value and read by the key's own reader, so a value means the
// same, bit for bit, from a flag as from a line; the help and the unknown-key message list the
// rows. Ranges are checked by the readers; a request's physical limits (β, positions, reach)
// are the Generator's (include/toho/generator.hpp), checked per request.
#include <map>
#include <nlohmann/json.hpp>
#include <span>
#include <string>
#include <string_view>

#include "cli/request_spec.hpp"
#include "cli/start_pose.hpp"

namespace toho::cli {

struct ResolvedSegment;

// What a request's echo is made of beyond its spec: the values resolved for it.
struct ResolvedRequest {
  uint64_t id = 0;
  uint32_t variation = 0;
  std::string task;                          // the model's first task when the spec names none
  std::array<float, 3> start_translation{};  // given, or standing the body on the ground
  const ResolvedSegment* approach = nullptr;
  const ResolvedSegment* manipulation = nullptr;
};

struct RequestField {
  const char* key;   // the requests-file key
  const char* flag;  // the toho generate flag, or nullptr for a key only
  const char* form;  // the flag's value as the help writes it
  const char* json;  // the key's JSON value as the help writes it
  const char* doc;   // one line for the help
  // Reads the key's JSON value into the spec; errors are UsageErrors starting with `at`.
  void (*read)(const nlohmann::json& value, RequestSpec& spec, const std::string& at, StartPoses& poses);
  // The flag's text as keys and JSON values ({key: value} for most; --object-pose and --tau
  // set two keys). Errors start with `at`.
  nlohmann::json (*flag_keys)(const RequestField& field, const std::string& text, const std::string& at);
  // The key's value in the echo, or nullptr when the resolved schedule keys say it.
  nlohmann::json (*echo)(const RequestSpec& spec, const ResolvedRequest& resolved);
};

std::span<const RequestField> request_fields();
// The field `flag` sets, or nullptr.
const RequestField* request_field_for_flag(std::string_view flag);

// A requests line's keys over `spec`, in the table's order (so a line's τ spec wins over its
// frames, as a flag's does); `where` ("FILE:LINE") starts every error. Unknown keys are
// refused, listing the keys.
void apply_request_keys(const nlohmann::json& line, RequestSpec& spec, const std::string& where, StartPoses& poses);

// Collects request flags, then applies them as one line of keys (the last of a repeated flag
// wins; the table's order decides between flags, as between a line's keys).
class RequestFlags {
 public:
  // Takes `text` as the value of `field`'s flag; errors name the flag (`command: --flag`).
  void take(const RequestField& field, const std::string& text, const std::string& command);
  void apply(RequestSpec& spec, StartPoses& poses) const;

 private:
  nlohmann::json keys_ = nlohmann::json::object();
  std::map<std::string, std::string> at_;  // key -> the flag that gave it, for errors
};

// The request echo: every echoed key of the table, as the reader takes it, so that a line made
// of it gives the same motion bit for bit.
nlohmann::json request_echo(const RequestSpec& spec, const ResolvedRequest& resolved);

// For the help: the request flags (one line each), and every key with its form.
std::string request_flags_help();
std::string request_keys_help();
// "id, task, ...": the unknown-key message's list.
std::string request_key_list();

}  // namespace toho::cli
