#pragma once
// Every JSON the project reads from a file or a line (safetensors headers, manifests, requests,
// start poses, marker tables, a motion's source) goes through parse_bounded_json: nesting
// deeper than kMaxJsonDepth, a NUL byte or anything after the value is an error before the
// value is built. Deep nesting would otherwise overflow the stack later (nlohmann's serializer
// is recursive, and errors dump what they refuse), and the Python reader refuses what the
// C++ one must not accept. json_excerpt keeps error messages short whatever the input.
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace toho::weights {

inline constexpr int kMaxJsonDepth = 64;

// `where` starts every message ("requests.jsonl:3: not valid JSON: ..."). With
// `duplicate_key`, the first key that an object holds twice is stored there (empty if none);
// without it, duplicates keep the last value as nlohmann does. Time and memory are linear in
// the text: the limits are checked by a SAX pass, and the value is then built by the plain
// parser (nlohmann's callback parser rescans the parent object at every child's end, which made
// a 300,000-tensor header take minutes).
nlohmann::json parse_bounded_json(std::string_view text, const std::string& where,
                                  std::string* duplicate_key = nullptr);

// value.dump(), cut to at most `limit` characters with "..." (for messages).
std::string json_excerpt(const nlohmann::json& value, size_t limit = 120);

}  // namespace toho::weights
