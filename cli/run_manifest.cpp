#include "cli/run_manifest.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <memory>

#include "toho/error.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho::cli {

std::string file_sha256(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open it to hash it");
  const std::unique_ptr<EVP_MD_CTX, decltype(&EVP_MD_CTX_free)> ctx(EVP_MD_CTX_new(), EVP_MD_CTX_free);
  if (!ctx || EVP_DigestInit_ex(ctx.get(), EVP_sha256(), nullptr) != 1) throw Error("OpenSSL: SHA-256 unavailable");
  std::vector<char> buffer(1 << 16);
  while (in) {
    in.read(buffer.data(), static_cast<std::streamsize>(buffer.size()));
    if (in.gcount() > 0) EVP_DigestUpdate(ctx.get(), buffer.data(), static_cast<size_t>(in.gcount()));
  }
  if (in.bad()) throw Error(path.string() + ": read error while hashing it");
  unsigned char digest[EVP_MAX_MD_SIZE];
  unsigned int size = 0;
  EVP_DigestFinal_ex(ctx.get(), digest, &size);
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (unsigned int i = 0; i < size; ++i) out += {hex[digest[i] >> 4], hex[digest[i] & 15]};
  return out;
}

RunManifest::RunManifest(std::filesystem::path folder)
    : folder_(std::move(folder)), path_(folder_ / "manifest.jsonl") {}

void RunManifest::append(const nlohmann::json& entry) const {
  const std::string line = entry.dump() + "\n";
  const int fd = ::open(path_.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path_.string() + ": cannot open it to append: " + std::strerror(errno));
  const ssize_t wrote = ::write(fd, line.data(), line.size());
  const int error = errno;
  const bool synced = ::fsync(fd) == 0;
  ::close(fd);
  if (wrote != static_cast<ssize_t>(line.size()) || !synced) {
    throw Error(path_.string() + ": cannot append a line: " + std::strerror(error));
  }
}

std::set<std::string> RunManifest::completed() const {
  std::set<std::string> done;
  std::ifstream in(path_);
  for (std::string line; std::getline(in, line);) {
    nlohmann::json e;
    try {
      e = weights::parse_bounded_json(line, path_.string());
    } catch (const Error&) {
      continue;  // a torn last line, from a kill: its request is redone
    }
    if (!e.is_object() || !e.contains("name") || !e["name"].is_string() || e.contains("error")) continue;
    if (!e.contains("sha256") || !e["sha256"].is_object()) continue;
    bool whole = !e["sha256"].empty();
    for (const auto& [file, sum] : e["sha256"].items()) {
      const auto path = folder_ / file;
      std::error_code ec;
      whole = whole && sum.is_string() && std::filesystem::is_regular_file(path, ec) && file_sha256(path) == sum;
    }
    if (whole) done.insert(e["name"].get<std::string>());
  }
  return done;
}

}  // namespace toho::cli
