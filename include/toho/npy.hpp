#pragma once
// NumPy's .npy array format, versions 1.0, 2.0 and 3.0: "\x93NUMPY", two version bytes, a u16
// (1.0) or u32 (2.0, 3.0) header length, the header (a Python dict literal
// {'descr': '<f8', 'fortran_order': False, 'shape': (10475, 3), } padded with spaces and a
// newline), then the raw elements. SMPL-X body files and AMASS motions are .npz archives of
// these (include/toho/npz.hpp).
//
// The header is read by a small strict parser of exactly that dict form, never a Python eval.
// Every failure is one toho::Error that starts with the caller's `where` ("SMPLX_NEUTRAL.npz:
// member 'shapedirs.npy'") and says what is wrong; sizes are checked for overflow and nothing
// is read out of bounds.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

namespace toho {

// Element types with byte order '<', '|' or '=' (this machine is little-endian). '|O' (object:
// pickled Python objects) is recognised so that callers can skip it; it cannot be read.
enum class NpyType {
  float16,
  float32,
  float64,
  int8,
  int16,
  int32,
  int64,
  uint8,
  uint16,
  uint32,
  uint64,
  boolean,
  unicode,  // '<U<n>': n UTF-32LE code points per element, NUL-padded
  bytes,    // '|S<n>': n bytes per element, NUL-padded
  object,   // '|O': a pickle, not the elements
};

struct NpyHeader {
  NpyType type = NpyType::float64;
  uint32_t item_size = 8;       // bytes per element (4n for '<U<n>', n for '|S<n>', 8 for '|O')
  bool fortran_order = false;   // column-major data
  std::vector<uint64_t> shape;  // empty: a 0-d array, one element
  std::string descr;            // as the file spells it, e.g. "<f8"

  // Product of the shape. Throws toho::Error if it overflows 64 bits (a parsed header never does).
  uint64_t count() const;
  // count() * item_size, the bytes of data that follow the header (throws on overflow).
  uint64_t data_bytes() const;
};

struct NpyArray {
  NpyHeader header;
  // The elements in file order (Fortran order stays column-major), exactly header.data_bytes()
  // bytes, little-endian. Empty for object arrays: their pickle is not kept.
  std::vector<std::byte> data;
};

// Bytes the header occupies (magic, version, length field and dict), i.e. where the data
// starts, from the first 12 bytes of a .npy image (fewer if the image is shorter). Checks the
// magic, the version and the 1 MiB header limit, not the dict. Lets a reader of a compressed
// archive inflate only the header.
size_t npy_header_bytes(std::span<const std::byte> first_bytes, const std::string& where);

// Parses the header at the start of `bytes` (the whole image, or at least the header) and sets
// *data_offset to where the data starts. Does not look at the data.
NpyHeader parse_npy_header(std::span<const std::byte> bytes, size_t* data_offset, const std::string& where);
// Parses a whole .npy image: the header, and exactly data_bytes() of data after it (an object
// array's pickle is skipped unread).
NpyArray parse_npy(std::span<const std::byte> bytes, const std::string& where);
// Reads a .npy file; errors name the path.
NpyArray read_npy(const std::filesystem::path& path);

// The .npy image of `header` and its data (version 1.0 unless the header needs 2.0; the header
// padded so that the data starts at a multiple of 64, as numpy writes it). `descr` is ignored and
// rewritten from type and item_size ('<f4', '|u1', '<U5', ...). Throws for object arrays and when
// data.size() != header.data_bytes().
std::vector<std::byte> serialize_npy(const NpyHeader& header, std::span<const std::byte> data);

// Conversions. They always return C (row-major) order, transposing Fortran-order data.
// Any numeric type, bool included (true = 1); an error for object and string arrays.
std::vector<float> npy_to_float(const NpyArray& array, const std::string& where);
std::vector<double> npy_to_double(const NpyArray& array, const std::string& where);
// Integer and bool types only (floats are an error, not truncated); a uint64 above INT64_MAX is
// an error naming the element.
std::vector<int64_t> npy_to_int64(const NpyArray& array, const std::string& where);
// The text of a 0-d or one-element string array: '<U' (UTF-32LE, converted to UTF-8) or '|S'
// (the bytes as they are), trailing NULs removed.
std::string npy_to_string(const NpyArray& array, const std::string& where);

// "float32", "uint64", "unicode", ...
std::string to_string(NpyType type);
// "(10475, 3)", "(3,)", "()": numpy's spelling, for messages.
std::string npy_shape_string(std::span<const uint64_t> shape);

}  // namespace toho
