#include "cli/option_reader.hpp"

#include <cmath>
#include <sstream>
#include <utility>

#include "cli/commands.hpp"

namespace toho::cli {

OptionReader::OptionReader(std::string command, const std::vector<std::string>& args, std::string unknown_hint)
    : command_(std::move(command)), unknown_hint_(std::move(unknown_hint)), args_(args) {}

bool OptionReader::next() {
  if (next_ >= args_.size()) return false;
  current_ = next_++;
  return true;
}

const std::string& OptionReader::arg() const { return args_.at(current_); }

bool OptionReader::is(std::string_view option) const { return arg() == option; }

bool OptionReader::take_positional(std::string& into) const {
  if (!arg().empty() && arg()[0] == '-') unknown();
  if (!into.empty()) return false;
  into = arg();
  return true;
}

const std::string& OptionReader::value() {
  if (next_ >= args_.size()) throw UsageError(command_ + ": " + arg() + " needs a value");
  return args_[next_++];
}

bool OptionReader::on_off() {
  const std::string& mode = value();
  if (mode != "on" && mode != "off")
    throw UsageError(command_ + ": " + arg() + " must be on or off, not '" + mode + "'");
  return mode == "on";
}

void OptionReader::unknown() const { throw UsageError(command_ + ": unknown option '" + arg() + "'" + unknown_hint_); }

void refuse_overwrite(const std::string& command, const std::filesystem::path& path, bool force) {
  if (!force && !path.empty() && std::filesystem::exists(path)) {
    throw UsageError(command + ": " + path.string() + " exists; pass --force to overwrite it");
  }
}

std::vector<float> parse_floats(const std::string& text, const std::string& flag, size_t min_count, size_t max_count) {
  std::vector<float> values;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) {
    size_t used = 0;
    float v = 0;
    try {
      v = std::stof(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && item[used] == ' ') ++used;
    if (item.empty() || used != item.size() || !std::isfinite(v)) {
      throw UsageError(flag + ": '" + item + "' is not a number (in '" + text + "')");
    }
    values.push_back(v);
  }
  if (values.size() < min_count || values.size() > max_count) {
    throw UsageError(flag + " takes " +
                     (min_count == max_count ? std::to_string(min_count)
                                             : std::to_string(min_count) + " to " + std::to_string(max_count)) +
                     " comma-separated numbers, not '" + text + "'");
  }
  return values;
}

}  // namespace toho::cli
