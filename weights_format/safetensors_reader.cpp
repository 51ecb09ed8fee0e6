#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>
#include <set>
#include <vector>

#include "toho/error.hpp"
#include "weights_format/bounded_json.hpp"
#include "weights_format/safetensors.hpp"

namespace toho::weights {
namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& source, const std::string& what) { throw Error(source + ": " + what); }

// nlohmann keeps the last of duplicate keys silently; this callback rejects them instead.
uint64_t checked_product(const std::vector<uint64_t>& factors, uint64_t last, bool& overflow) {
  uint64_t product = last;
  for (uint64_t f : factors) overflow = overflow || __builtin_mul_overflow(product, f, &product);
  return product;
}

TensorEntry parse_entry(const std::string& name, const json& value, uint64_t data_size, const std::string& source) {
  const std::string where = "tensor '" + name + "'";
  if (!value.is_object()) fail(source, where + ": header entry is not an object");
  for (const auto& [key, unused] : value.items()) {
    if (key != "dtype" && key != "shape" && key != "data_offsets")
      fail(source, where + ": unknown field '" + key + "'");
  }
  TensorEntry entry;
  entry.name = name;
  const auto dtype = value.find("dtype");
  if (dtype == value.end() || !dtype->is_string()) fail(source, where + ": 'dtype' is missing or not a string");
  const auto parsed = parse_dtype(dtype->get_ref<const std::string&>());
  if (!parsed) {
    fail(source, where + ": unsupported dtype " + dtype->get<std::string>() + " (supported: F32, F16, BF16)");
  }
  entry.dtype = *parsed;
  const auto shape = value.find("shape");
  if (shape == value.end() || !shape->is_array()) fail(source, where + ": 'shape' is missing or not an array");
  for (const auto& dim : *shape) {
    if (!dim.is_number_unsigned())
      fail(source, where + ": shape entry " + dim.dump() + " is not a non-negative integer");
    entry.shape.push_back(dim.get<uint64_t>());
  }
  const auto offsets = value.find("data_offsets");
  if (offsets == value.end() || !offsets->is_array() || offsets->size() != 2 || !(*offsets)[0].is_number_unsigned() ||
      !(*offsets)[1].is_number_unsigned()) {
    fail(source, where + ": 'data_offsets' must be two non-negative integers");
  }
  entry.begin = (*offsets)[0].get<uint64_t>();
  entry.end = (*offsets)[1].get<uint64_t>();
  if (entry.begin > entry.end) {
    fail(source, where + ": data_offsets [" + std::to_string(entry.begin) + ", " + std::to_string(entry.end) +
                     "] end before they begin");
  }
  if (entry.end > data_size) {
    fail(source, where + ": data_offsets end at byte " + std::to_string(entry.end) + " but the data section has " +
                     std::to_string(data_size) + " bytes (truncated file?)");
  }
  bool overflow = false;
  const uint64_t expected = checked_product(entry.shape, dtype_size(entry.dtype), overflow);
  if (overflow || expected != entry.end - entry.begin) {
    fail(source, where + ": shape x dtype needs " +
                     (overflow ? std::string("more than 2^64") : std::to_string(expected)) +
                     " bytes, data_offsets give " + std::to_string(entry.end - entry.begin));
  }
  return entry;
}

}  // namespace

uint64_t TensorEntry::elements() const {
  uint64_t n = 1;
  for (uint64_t d : shape) n *= d;  // bounded by the validated byte size
  return n;
}

SafetensorsLayout parse_safetensors(std::span<const std::byte> file, const std::string& source) {
  if (file.size() < 8)
    fail(source, "file has " + std::to_string(file.size()) + " bytes, too short for a safetensors header");
  uint64_t header_bytes = 0;
  std::memcpy(&header_bytes, file.data(), 8);
  if (header_bytes > kMaxHeaderBytes) {
    fail(source, "header length " + std::to_string(header_bytes) + " is over the 100 MB limit");
  }
  if (header_bytes > file.size() - 8) {
    fail(source, "header length " + std::to_string(header_bytes) + " runs past the end of the file (" +
                     std::to_string(file.size()) + " bytes)");
  }
  const auto* text = reinterpret_cast<const char*>(file.data() + 8);
  std::string duplicate;
  const json header = parse_bounded_json(std::string_view(text, header_bytes), source + ": header", &duplicate);
  if (!duplicate.empty()) fail(source, "header names '" + duplicate + "' twice");
  if (!header.is_object()) fail(source, "header is not a JSON object");
  const size_t tensors = header.size() - (header.contains("__metadata__") ? 1 : 0);
  if (tensors > kMaxTensors) {
    fail(source,
         "header names " + std::to_string(tensors) + " tensors, over the limit of " + std::to_string(kMaxTensors));
  }

  SafetensorsLayout layout;
  layout.data_offset = 8 + header_bytes;
  const uint64_t data_size = file.size() - layout.data_offset;
  for (const auto& [name, value] : header.items()) {
    if (name == "__metadata__") {
      if (!value.is_object()) fail(source, "__metadata__ is not an object");
      for (const auto& [key, text_value] : value.items()) {
        if (!text_value.is_string()) fail(source, "__metadata__ value '" + key + "' is not a string");
        layout.metadata.emplace(key, text_value.get<std::string>());
      }
      continue;
    }
    layout.tensors.push_back(parse_entry(name, value, data_size, source));
  }
  // The data section must be covered exactly: no overlaps, no holes, nothing after the end.
  std::sort(layout.tensors.begin(), layout.tensors.end(), [](const TensorEntry& a, const TensorEntry& b) {
    return a.begin != b.begin ? a.begin < b.begin : a.end < b.end;
  });
  uint64_t covered = 0;
  for (const auto& entry : layout.tensors) {
    if (entry.begin < covered) {
      fail(source, "tensor '" + entry.name + "' (bytes " + std::to_string(entry.begin) + ".." +
                       std::to_string(entry.end) + ") overlaps the tensor before it, which ends at byte " +
                       std::to_string(covered));
    }
    if (entry.begin > covered) {
      fail(source, "bytes " + std::to_string(covered) + ".." + std::to_string(entry.begin) +
                       " of the data section belong to no tensor (the next is '" + entry.name + "')");
    }
    covered = entry.end;
  }
  if (covered != data_size) {
    fail(source, "the data section has " + std::to_string(data_size) + " bytes but the tensors cover " +
                     std::to_string(covered));
  }
  return layout;
}

SafetensorsFile::SafetensorsFile(const std::string& path)
    : file_(path), layout_(parse_safetensors(file_.bytes(), path)) {}

const TensorEntry* SafetensorsFile::find(const std::string& name) const {
  for (const auto& entry : layout_.tensors) {
    if (entry.name == name) return &entry;
  }
  return nullptr;
}

std::span<const std::byte> SafetensorsFile::bytes(const TensorEntry& entry) const {
  return file_.bytes().subspan(layout_.data_offset + entry.begin, entry.end - entry.begin);
}

}  // namespace toho::weights
