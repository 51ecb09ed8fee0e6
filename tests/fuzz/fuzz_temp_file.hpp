#pragma once
// For fuzz targets whose parser reads a file: the input written to one file per process
// (named by the process id, so that libFuzzer's -jobs/-fork workers do not share it), rewritten
// for each input and removed at exit. In /dev/shm where there is one: on a disk, writeback of
// the rewritten file made a run 10 times slower on a busy machine.
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

namespace toho::fuzz {

class TempFile {
 public:
  // `suffix` is the extension the parser looks at, e.g. ".npz" or ".json".
  explicit TempFile(const std::string& suffix)
      : path_((directory() / ("toho_fuzz_" + std::to_string(static_cast<long>(getpid())) + suffix)).string()) {}
  ~TempFile() {
    std::error_code ignored;
    std::filesystem::remove(path_, ignored);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;

  // Replaces the file's contents with the input; aborts if it cannot (a broken harness, not a
  // finding of the parser).
  const std::string& write(const uint8_t* data, size_t size) const {
    std::ofstream out(path_, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    out.close();
    if (!out) {
      std::fprintf(stderr, "fuzz harness: cannot write %s\n", path_.c_str());
      std::abort();
    }
    return path_;
  }
  const std::string& path() const { return path_; }

 private:
  static std::filesystem::path directory() {
    std::error_code ignored;
    if (std::filesystem::is_directory("/dev/shm", ignored)) return "/dev/shm";
    return std::filesystem::temp_directory_path();
  }
  std::string path_;
};

}  // namespace toho::fuzz
