#pragma once
// The safetensors container (docs/WEIGHTS.md): [u64 LE header length N][N bytes of JSON][data].
// The parser validates everything before any tensor byte is touched, so a hostile file gives
// one toho::Error naming the file, the tensor and what is wrong, and never an out-of-bounds read.
#include <cstdint>
#include <map>
#include <span>
#include <string>
#include <vector>

#include "weights_format/dtype.hpp"
#include "weights_format/mapped_file.hpp"

namespace toho::weights {

constexpr uint64_t kMaxHeaderBytes = 100ull << 20;
// A model holds a few hundred tensors; the limit keeps a hostile header small and fast to refuse.
constexpr uint64_t kMaxTensors = 65536;

struct TensorEntry {
  std::string name;
  DType dtype = DType::f32;
  std::vector<uint64_t> shape;
  uint64_t begin = 0;  // byte offsets into the data section
  uint64_t end = 0;
  uint64_t elements() const;
};

struct SafetensorsLayout {
  std::vector<TensorEntry> tensors;  // in data order
  std::map<std::string, std::string> metadata;
  uint64_t data_offset = 0;  // 8 + header length
};

// Parses and validates the header of a whole file image. `source` names it in errors.
SafetensorsLayout parse_safetensors(std::span<const std::byte> file, const std::string& source);

// A memory-mapped safetensors file.
class SafetensorsFile {
 public:
  explicit SafetensorsFile(const std::string& path);

  const std::string& path() const { return file_.path(); }
  const SafetensorsLayout& layout() const { return layout_; }
  const TensorEntry* find(const std::string& name) const;
  std::span<const std::byte> bytes(const TensorEntry& entry) const;

 private:
  MappedFile file_;
  SafetensorsLayout layout_;
};

struct TensorToWrite {
  std::string name;
  DType dtype = DType::f32;
  std::vector<uint64_t> shape;
  std::vector<std::byte> bytes;  // product(shape) * dtype_size bytes, little-endian
};

// The file image: tensors in name order, header padded with spaces to a multiple of 8.
std::vector<std::byte> serialize_safetensors(const std::vector<TensorToWrite>& tensors,
                                             const std::map<std::string, std::string>& metadata);
// Writes atomically: a temporary file beside `path`, then a rename. Throws toho::Error naming
// the path on failure and leaves nothing behind.
void write_file_atomically(const std::string& path, std::span<const std::byte> contents);

}  // namespace toho::weights
