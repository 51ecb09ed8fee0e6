#pragma once
// The subcommands of the `toho` executable. Each takes the arguments after its name and
// returns the process exit status; bad usage throws UsageError.
#include <stdexcept>
#include <string>
#include <vector>

namespace toho::cli {

class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

int devices_command(const std::vector<std::string>& args);
int selftest_command(const std::vector<std::string>& args);
int init_weights_command(const std::vector<std::string>& args);
int info_command(const std::vector<std::string>& args);
int body_command(const std::vector<std::string>& args);
int generate_command(const std::vector<std::string>& args);
int object_command(const std::vector<std::string>& args);
int upsample_command(const std::vector<std::string>& args);

extern const char* const kDevicesHelp;
extern const char* const kSelftestHelp;
extern const char* const kInitWeightsHelp;
extern const char* const kInfoHelp;
extern const char* const kBodyHelp;
extern const char* const kGenerateHelp;
extern const char* const kObjectHelp;
extern const char* const kUpsampleHelp;

}  // namespace toho::cli
