#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "toho/error.hpp"
#include "weights_format/file_sync.hpp"
#include "weights_format/safetensors.hpp"

namespace toho::weights {

std::vector<std::byte> serialize_safetensors(const std::vector<TensorToWrite>& tensors,
                                             const std::map<std::string, std::string>& metadata) {
  std::vector<const TensorToWrite*> ordered;
  for (const auto& t : tensors) ordered.push_back(&t);
  std::sort(ordered.begin(), ordered.end(), [](const auto* a, const auto* b) { return a->name < b->name; });

  nlohmann::json header = nlohmann::json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  uint64_t offset = 0;
  for (const auto* t : ordered) {
    if (t->name == "__metadata__" || t->name.empty())
      throw Error("safetensors writer: invalid tensor name '" + t->name + "'");
    if (header.contains(t->name)) throw Error("safetensors writer: tensor '" + t->name + "' given twice");
    uint64_t expected = dtype_size(t->dtype);
    for (uint64_t d : t->shape) expected *= d;
    if (expected != t->bytes.size()) {
      throw Error("safetensors writer: tensor '" + t->name + "' has " + std::to_string(t->bytes.size()) +
                  " bytes, its shape and dtype need " + std::to_string(expected));
    }
    header[t->name] = {
        {"dtype", dtype_name(t->dtype)}, {"shape", t->shape}, {"data_offsets", {offset, offset + expected}}};
    offset += expected;
  }
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  const uint64_t header_bytes = text.size();

  std::vector<std::byte> image(8 + header_bytes + offset);
  std::memcpy(image.data(), &header_bytes, 8);
  std::memcpy(image.data() + 8, text.data(), header_bytes);
  std::byte* data = image.data() + 8 + header_bytes;
  for (const auto* t : ordered) {
    std::copy(t->bytes.begin(), t->bytes.end(), data);
    data += t->bytes.size();
  }
  return image;
}

void write_file_atomically(const std::string& path, std::span<const std::byte> contents) {
  const std::string temporary = path + ".tmp." + std::to_string(::getpid());
  std::FILE* file = std::fopen(temporary.c_str(), "wb");
  if (file == nullptr) throw Error("cannot create " + temporary + ": " + std::strerror(errno));
  const bool written = std::fwrite(contents.data(), 1, contents.size(), file) == contents.size() &&
                       std::fflush(file) == 0 && ::fsync(::fileno(file)) == 0;
  const bool closed = std::fclose(file) == 0;
  if (!written || !closed) {
    std::remove(temporary.c_str());
    throw Error("cannot write " + path + " (" + std::to_string(contents.size()) + " bytes): " + std::strerror(errno));
  }
  std::error_code error;
  std::filesystem::rename(temporary, path, error);
  if (error) {
    std::remove(temporary.c_str());
    throw Error("cannot rename " + temporary + " to " + path + ": " + error.message());
  }
  sync_parent_folder(path);
}

}  // namespace toho::weights
