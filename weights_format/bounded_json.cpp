#include "weights_format/bounded_json.hpp"

#include "toho/error.hpp"

namespace toho::weights {

nlohmann::json parse_bounded_json(std::string_view text, const std::string& where, const JsonParseCallback& callback) {
  const size_t nul = text.find('\0');
  if (nul != std::string_view::npos) {
    throw Error(where + ": not valid JSON: a NUL byte at offset " + std::to_string(nul));
  }
  const auto bounded = [&](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    const bool opens = event == nlohmann::json::parse_event_t::object_start ||
                       event == nlohmann::json::parse_event_t::array_start;
    if (opens && depth >= kMaxJsonDepth) {
      throw Error(where + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels (the limit for every JSON toho reads)");
    }
    return callback ? callback(depth, event, parsed) : true;
  };
  try {
    // Strict: one value, nothing but whitespace after it.
    return nlohmann::json::parse(text.begin(), text.end(), bounded, true, false);
  } catch (const nlohmann::json::exception& e) {
    throw Error(where + ": not valid JSON: " + e.what());
  }
}

std::string json_excerpt(const nlohmann::json& value, size_t limit) {
  std::string text = value.dump();
  if (text.size() > limit) text = text.substr(0, limit) + "...";
  return text;
}

}  // namespace toho::weights
