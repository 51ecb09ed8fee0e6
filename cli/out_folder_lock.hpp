#pragma once
// The lock a `toho generate` run holds on its out folder, so that two runs never mix their files
// in one folder (the overwrite check alone is check-then-act). A run over all requests holds the
// folder exclusively; a run of one shard (--shard K/N) shares the folder with other shards and
// holds K/N exclusively, so a cluster's shards can write side by side (docs/BATCH.md) but no
// shard runs twice at once. flock(2): released by the kernel if the process dies.
#include <cstdint>
#include <filesystem>
#include <string>

namespace toho::cli {

class OutFolderLock {
 public:
  // Throws toho::Error at once, naming the folder and the holder (pid, what it runs), if
  // another run holds what this one needs.
  OutFolderLock(const std::filesystem::path& folder, uint64_t shard, uint64_t shards);
  ~OutFolderLock();
  OutFolderLock(const OutFolderLock&) = delete;
  OutFolderLock& operator=(const OutFolderLock&) = delete;

 private:
  struct Held {
    std::filesystem::path path;
    int fd = -1;
  };
  Held folder_, shard_;
};

}  // namespace toho::cli
