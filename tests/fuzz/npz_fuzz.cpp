// libFuzzer target for the .npy and .npz readers (include/toho/npy.hpp, include/toho/npz.hpp):
// an input that starts with the .npy magic is parsed as one .npy image in memory, any other is
// written to a file and opened as an .npz archive, every member's header, data (under a small
// limit) and first row read and converted. Each must succeed or raise one toho::Error; a crash,
// a sanitizer report, another exception, a hang or an allocation past -malloc_limit_mb is a
// finding (the archive's members may declare gigabytes: the reader must refuse before it
// allocates them).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <string>

#include "tests/fuzz/fuzz_temp_file.hpp"
#include "toho/error.hpp"
#include "toho/npy.hpp"
#include "toho/npz.hpp"

namespace {

// Data past this is refused by read(name, max_bytes): small enough that the fuzzer's inputs
// (a few KiB) can reach it through deflate, large enough for the corpus's arrays.
constexpr uint64_t kMaxMemberBytes = 1 << 20;

// The conversions every reader of an array uses; each may refuse the type with a toho::Error.
void convert(const toho::NpyArray& array, const std::string& where) {
  const auto attempt = [&](auto&& convert_one) {
    try {
      convert_one();
    } catch (const toho::Error&) {
    }
  };
  attempt([&] { (void)toho::npy_to_float(array, where); });
  attempt([&] { (void)toho::npy_to_double(array, where); });
  attempt([&] { (void)toho::npy_to_int64(array, where); });
  attempt([&] { (void)toho::npy_to_string(array, where); });
}

void fuzz_npy(std::span<const std::byte> bytes) {
  try {
    size_t data_offset = 0;
    (void)toho::parse_npy_header(bytes, &data_offset, "fuzz.npy");
  } catch (const toho::Error&) {
  }
  try {
    convert(toho::parse_npy(bytes, "fuzz.npy"), "fuzz.npy");
  } catch (const toho::Error&) {
  }
}

void fuzz_npz(const std::string& path) {
  toho::NpzReader npz = toho::NpzReader::open(path);
  for (const std::string& name : npz.names()) {
    (void)npz.contains(name);
    try {
      (void)npz.header(name);
    } catch (const toho::Error&) {
    }
    try {
      convert(npz.read(name, kMaxMemberBytes), name);
    } catch (const toho::Error&) {
    }
    try {
      convert(npz.read_leading(name, 1), name);
    } catch (const toho::Error&) {
    }
  }
  try {
    (void)npz.read("missing member", kMaxMemberBytes);
  } catch (const toho::Error&) {
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const toho::fuzz::TempFile file(".npz");
  const std::span<const std::byte> bytes(reinterpret_cast<const std::byte*>(data), size);
  if (size >= 6 && std::memcmp(data, "\x93NUMPY", 6) == 0) {
    fuzz_npy(bytes);
    return 0;
  }
  try {
    fuzz_npz(file.write(data, size));
  } catch (const toho::Error&) {
  }
  return 0;
}
