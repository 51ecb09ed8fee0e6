#pragma once
// manifest.jsonl in a toho generate output folder (docs/BATCH.md): one line per finished or
// failed request, appended whole, so that shards writing into one folder and a killed run
// leave a record a later `--resume` can trust.
#include <cstdint>
#include <filesystem>
#include <set>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace toho::cli {

// The lowercase hex SHA-256 of a file's bytes (OpenSSL); throws toho::Error naming the file.
std::string file_sha256(const std::filesystem::path& path);

class RunManifest {
 public:
  explicit RunManifest(std::filesystem::path folder);
  // Appends `entry` as one line with a single write(2) on an O_APPEND descriptor: concurrent
  // writers never interleave within a line.
  void append(const nlohmann::json& entry) const;
  // The names of requests the manifest records as done whose files all still exist with the
  // recorded SHA-256 (a torn last line, from a kill, is ignored).
  std::set<std::string> completed() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path folder_, path_;
};

}  // namespace toho::cli
