#include "cli/out_folder_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>

#include "toho/error.hpp"

namespace toho::cli {
namespace {

// Opens (creating) `path` and takes the flock; on conflict, throws naming the holder from the
// line it wrote in the file.
int take(const std::filesystem::path& path, int operation, const std::string& what, const std::string& folder) {
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) throw Error(path.string() + ": cannot open the out folder's lock: " + std::strerror(errno));
  if (::flock(fd, operation | LOCK_NB) != 0) {
    const int error = errno;
    ::close(fd);
    if (error != EWOULDBLOCK) throw Error(path.string() + ": cannot lock it: " + std::strerror(error));
    std::ifstream in(path);
    std::string holder;
    std::getline(in, holder);
    throw Error(folder + " is in use by another toho generate (" + (holder.empty() ? "a run over it" : holder) + "); " +
                what + " cannot run beside it: wait for it, or give another --out");
  }
  return fd;
}

void release(int fd, const std::filesystem::path& path, bool remove) {
  if (fd < 0) return;
  // The file goes first, while it is still locked: a run that opens it after this sees a new one.
  if (remove) std::filesystem::remove(path);
  ::flock(fd, LOCK_UN);
  ::close(fd);
}

}  // namespace

OutFolderLock::OutFolderLock(const std::filesystem::path& folder, uint64_t shard, uint64_t shards) {
  const std::string name = folder.string();
  const bool sharded = shards > 1;
  const std::string what =
      sharded ? "shard " + std::to_string(shard) + "/" + std::to_string(shards) : "a run over all requests";
  folder_.path = folder / ".toho.lock";
  folder_.fd = take(folder_.path, sharded ? LOCK_SH : LOCK_EX, what, name);
  if (sharded) {
    shard_.path = folder / (".toho-shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".lock");
    try {
      shard_.fd = take(shard_.path, LOCK_EX, what, name);
    } catch (...) {
      release(folder_.fd, folder_.path, false);
      throw;
    }
  }
  // Who holds it, for the message a second run gives (best effort: the lock is what counts).
  const Held& mine = sharded ? shard_ : folder_;
  const std::string line = "pid " + std::to_string(::getpid()) + ", " + what + "\n";
  if (::ftruncate(mine.fd, 0) == 0) {
    [[maybe_unused]] const ssize_t wrote = ::pwrite(mine.fd, line.data(), line.size(), 0);
  }
}

OutFolderLock::~OutFolderLock() {
  release(shard_.fd, shard_.path, true);
  // Another shard may still share the folder's lock: only a run that can take it exclusively
  // now removes it.
  release(folder_.fd, folder_.path, folder_.fd >= 0 && ::flock(folder_.fd, LOCK_EX | LOCK_NB) == 0);
}

}  // namespace toho::cli
