#pragma once
// Walks a command's arguments one option at a time, so that every command words its usage
// errors ("needs a value", "unknown option", "exists; pass --force") the same way.
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace toho::cli {

class OptionReader {
 public:
  // `command` prefixes every message ("toho body"); `unknown_hint` is appended to the
  // unknown-option message (e.g. " (see toho generate --help)"). `args` must outlive the reader.
  OptionReader(std::string command, const std::vector<std::string>& args, std::string unknown_hint = "");

  // Moves to the next argument; false when there are none left.
  bool next();
  // The current argument; still the option after value() has taken its value.
  const std::string& arg() const;
  bool is(std::string_view option) const;
  // For the last branch of a command with one positional argument (NAME, FILE): an argument
  // starting with '-' is an unknown option (throws); any other goes into `into` while that is
  // empty. False when `into` already holds one, for the command to say so in its own words.
  bool take_positional(std::string& into) const;
  // Consumes the argument after the current option as its value.
  const std::string& value();
  // Consumes the value of an on|off option; any other value is a UsageError naming it.
  bool on_off();
  // Throws the unknown-option UsageError for the current argument.
  [[noreturn]] void unknown() const;

 private:
  std::string command_, unknown_hint_;
  const std::vector<std::string>& args_;
  size_t current_ = 0, next_ = 0;  // the argument arg() names; the one next() or value() takes
};

// Throws a UsageError when `path` names an existing file and --force was not given; an empty
// path (no such output asked for) passes.
void refuse_overwrite(const std::string& command, const std::filesystem::path& path, bool force);

// "x,y,z" and friends, as floats; throws UsageError naming the flag.
std::vector<float> parse_floats(const std::string& text, const std::string& flag, size_t min_count, size_t max_count);

}  // namespace toho::cli
