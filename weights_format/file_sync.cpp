#include "weights_format/file_sync.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "toho/error.hpp"

namespace toho::weights {
namespace {

void sync(const std::filesystem::path& path, int flags, bool folder) {
  const int fd = ::open(path.c_str(), flags | O_CLOEXEC);
  if (fd < 0) throw Error("cannot open " + path.string() + " to sync it: " + std::strerror(errno));
  const bool synced = ::fsync(fd) == 0 || (folder && (errno == EINVAL || errno == EROFS));
  const int error = errno;
  ::close(fd);
  if (!synced) throw Error("cannot sync " + path.string() + " to disk: " + std::strerror(error));
}

}  // namespace

void sync_file(const std::filesystem::path& path) { sync(path, O_RDONLY, false); }

void sync_parent_folder(const std::filesystem::path& path) {
  const std::filesystem::path parent = path.parent_path().empty() ? "." : path.parent_path();
  sync(parent, O_RDONLY | O_DIRECTORY, true);
}

}  // namespace toho::weights
