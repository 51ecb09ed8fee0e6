#include "weights_format/bounded_json.hpp"

#include <set>
#include <vector>

#include "toho/error.hpp"

namespace toho::weights {

namespace {

using json = nlohmann::json;

// The SAX pass: nesting depth, and (when asked) the first duplicate key. Builds nothing.
class LimitsCheck : public nlohmann::json_sax<json> {
 public:
  LimitsCheck(const std::string& where, bool track_keys) : where_(where), track_keys_(track_keys) {}

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return open(); }
  bool start_array(std::size_t) override { return open(); }
  bool end_object() override { return close(); }
  bool end_array() override { return close(); }
  bool key(string_t& key) override {
    if (track_keys_ && !keys_.back().insert(key).second && duplicate.empty()) duplicate = key;
    return true;
  }
  bool parse_error(std::size_t, const std::string&, const nlohmann::detail::exception& e) override {
    error = e.what();
    return false;
  }

  std::string duplicate, error;

 private:
  bool open() {
    if (++depth_ > kMaxJsonDepth) {
      throw Error(where_ + ": JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                  " levels (the limit for every JSON toho reads)");
    }
    if (track_keys_) keys_.emplace_back();
    return true;
  }
  bool close() {
    --depth_;
    if (track_keys_) keys_.pop_back();
    return true;
  }

  const std::string& where_;
  bool track_keys_;
  int depth_ = 0;
  std::vector<std::set<std::string>> keys_;  // one per open object or array (arrays stay empty)
};

}  // namespace

nlohmann::json parse_bounded_json(std::string_view text, const std::string& where, std::string* duplicate_key) {
  const size_t nul = text.find('\0');
  if (nul != std::string_view::npos) {
    throw Error(where + ": not valid JSON: a NUL byte at offset " + std::to_string(nul));
  }
  LimitsCheck limits(where, duplicate_key != nullptr);
  // Strict: one value, nothing but whitespace after it.
  if (!json::sax_parse(text.begin(), text.end(), &limits, json::input_format_t::json, true, false)) {
    throw Error(where + ": not valid JSON: " + limits.error);
  }
  if (duplicate_key != nullptr) *duplicate_key = limits.duplicate;
  try {
    return json::parse(text.begin(), text.end(), nullptr, true, false);
  } catch (const json::exception& e) {
    throw Error(where + ": not valid JSON: " + e.what());
  }
}

std::string json_excerpt(const nlohmann::json& value, size_t limit) {
  std::string text = value.dump();
  if (text.size() > limit) text = text.substr(0, limit) + "...";
  return text;
}

}  // namespace toho::weights
