#pragma once
// A read-only memory map of a whole file (POSIX mmap), unmapped on destruction.
#include <cstddef>
#include <span>
#include <string>

namespace toho::weights {

class MappedFile {
 public:
  // Throws toho::Error naming the path and the OS error if the file cannot be opened or mapped.
  explicit MappedFile(const std::string& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::span<const std::byte> bytes() const { return {data_, size_}; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  const std::byte* data_ = nullptr;
  size_t size_ = 0;
};

}  // namespace toho::weights
