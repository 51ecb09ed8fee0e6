#pragma once
// Every JSON the project reads from a file or a line (safetensors headers, manifests, requests,
// start poses, marker tables, a motion's source) goes through parse_bounded_json: nesting
// deeper than kMaxJsonDepth, a NUL byte or anything after the value is an error before the
// value is built. Deep nesting would otherwise overflow the stack later (nlohmann's serializer
// is recursive, and errors dump what they refuse), and the Python reader refuses what the
// C++ one must not accept. json_excerpt keeps error messages short whatever the input.
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace toho::weights {

inline constexpr int kMaxJsonDepth = 64;

using JsonParseCallback = std::function<bool(int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed)>;

// `where` starts every message ("requests.jsonl:3: not valid JSON: ..."). `callback`, when
// given, sees every event as nlohmann's parser callbacks do (e.g. to refuse duplicate keys).
nlohmann::json parse_bounded_json(std::string_view text, const std::string& where, const JsonParseCallback& callback = {});

// value.dump(), cut to at most `limit` characters with "..." (for messages).
std::string json_excerpt(const nlohmann::json& value, size_t limit = 120);

}  // namespace toho::weights
