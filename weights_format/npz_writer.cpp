// Writing .npz archives (include/toho/npz.hpp) with libzip.
#include <unistd.h>
#include <zip.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <filesystem>
#include <limits>
#include <mutex>

#include "toho/error.hpp"
#include "toho/npz.hpp"
#include "weights_format/file_sync.hpp"

namespace toho {
namespace {

// Code points of strictly valid UTF-8 (no overlong forms, surrogates or values past U+10FFFF).
// *bad_at is npos, or the offset of the first bad byte (and nothing is returned).
std::vector<uint32_t> decode_utf8(std::string_view text, size_t* bad_at) {
  std::vector<uint32_t> out;
  size_t i = 0;
  while (i < text.size()) {
    const auto lead = static_cast<uint8_t>(text[i]);
    size_t length = 0;
    uint32_t cp = 0, minimum = 0;
    if (lead < 0x80) {
      length = 1, cp = lead;
    } else if ((lead & 0xe0) == 0xc0) {
      length = 2, cp = lead & 0x1fu, minimum = 0x80;
    } else if ((lead & 0xf0) == 0xe0) {
      length = 3, cp = lead & 0x0fu, minimum = 0x800;
    } else if ((lead & 0xf8) == 0xf0) {
      length = 4, cp = lead & 0x07u, minimum = 0x10000;
    } else {
      *bad_at = i;
      return {};
    }
    if (i + length > text.size()) {
      *bad_at = i;
      return {};
    }
    for (size_t k = 1; k < length; ++k) {
      const auto next = static_cast<uint8_t>(text[i + k]);
      if ((next & 0xc0) != 0x80) {
        *bad_at = i;
        return {};
      }
      cp = (cp << 6) | (next & 0x3fu);
    }
    if (cp < minimum || cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
      *bad_at = i;
      return {};
    }
    out.push_back(cp);
    i += length;
  }
  *bad_at = std::string_view::npos;
  return out;
}

template <class T>
void add_values(NpzWriter& writer, std::string_view name, std::span<const uint64_t> shape, std::span<const T> values,
                NpyType type) {
  NpyArray array;
  array.header.type = type;
  array.header.item_size = sizeof(T);
  array.header.shape.assign(shape.begin(), shape.end());
  uint64_t count = 1;
  bool overflow = false;
  for (uint64_t d : shape) overflow = overflow || __builtin_mul_overflow(count, d, &count);
  if (overflow || count != values.size()) {
    throw Error(writer.path().string() + ": array '" + std::string(name) + "': " + std::to_string(values.size()) +
                " values for shape " + npy_shape_string(shape) + ", which needs " +
                (overflow ? std::string("more than 2^64") : std::to_string(count)));
  }
  const auto bytes = std::as_bytes(values);
  array.data.assign(bytes.begin(), bytes.end());
  writer.add(name, array);
}

}  // namespace

NpzWriter::NpzWriter(std::filesystem::path path, NpzCompression compression)
    : path_(std::move(path)), compression_(compression) {}
NpzWriter::~NpzWriter() = default;  // everything is in memory until commit()
NpzWriter::NpzWriter(NpzWriter&&) noexcept = default;
NpzWriter& NpzWriter::operator=(NpzWriter&&) noexcept = default;

void NpzWriter::add(std::string_view name, std::span<const uint64_t> shape, std::span<const float> values) {
  add_values(*this, name, shape, values, NpyType::float32);
}
void NpzWriter::add(std::string_view name, std::span<const uint64_t> shape, std::span<const double> values) {
  add_values(*this, name, shape, values, NpyType::float64);
}
void NpzWriter::add(std::string_view name, std::span<const uint64_t> shape, std::span<const int64_t> values) {
  add_values(*this, name, shape, values, NpyType::int64);
}
void NpzWriter::add(std::string_view name, std::span<const uint64_t> shape, std::span<const uint32_t> values) {
  add_values(*this, name, shape, values, NpyType::uint32);
}
void NpzWriter::add(std::string_view name, std::span<const uint64_t> shape, std::span<const int32_t> values) {
  add_values(*this, name, shape, values, NpyType::int32);
}

void NpzWriter::add(std::string_view name, const NpyArray& array) { add_member(name, array.header, array.data); }

void NpzWriter::add_string(std::string_view name, std::string_view utf8) {
  size_t bad_at = 0;
  const std::vector<uint32_t> code_points = decode_utf8(utf8, &bad_at);
  if (bad_at != std::string_view::npos) {
    throw Error(path_.string() + ": array '" + std::string(name) + "': the string is not valid UTF-8 (byte " +
                std::to_string(bad_at) + ")");
  }
  // numpy gives even '' one character: np.array('') is '<U1'.
  const size_t length = std::max<size_t>(code_points.size(), 1);
  if (length > std::numeric_limits<uint32_t>::max() / 4) {
    throw Error(path_.string() + ": array '" + std::string(name) + "': the string is over 4 GiB");
  }
  NpyHeader header;
  header.type = NpyType::unicode;
  header.item_size = static_cast<uint32_t>(4 * length);
  std::vector<std::byte> data(4 * length);  // zeros: the NUL padding of '' stays
  if (!code_points.empty()) std::memcpy(data.data(), code_points.data(), data.size());  // little-endian machine
  add_member(name, header, data);
}

void NpzWriter::add_member(std::string_view name, const NpyHeader& header, std::span<const std::byte> data) {
  const std::string where = path_.string() + ": array '" + std::string(name) + "'";
  if (committed_) throw Error(where + ": the archive is already committed");
  if (name.empty() || name.find('/') != std::string_view::npos || name.find('\0') != std::string_view::npos) {
    throw Error(where + ": invalid array name (it must be non-empty, without '/' or NUL)");
  }
  for (const auto& m : members_) {
    if (m.name == name) throw Error(where + ": added twice");
  }
  if (header.type == NpyType::object) {
    throw Error(where + ": object arrays cannot be written (np.load would need allow_pickle)");
  }
  NpyHeader checked = header;
  const uint64_t needed = checked.data_bytes();
  if (data.size() != needed) {
    throw Error(where + ": " + std::to_string(data.size()) + " bytes of data for shape " +
                npy_shape_string(header.shape) + " of " + to_string(header.type) + ", which needs " +
                std::to_string(needed));
  }
  members_.push_back({std::string(name), serialize_npy(header, data)});
}

void NpzWriter::commit() {
  const std::string file = path_.string();
  if (committed_) throw Error(file + ": the archive is already committed");
  if (members_.empty()) throw Error(file + ": no arrays to write (an empty archive is not a valid .npz here)");
  // libzip names a missing folder only as a temporary file it could not create.
  const std::filesystem::path folder = path_.parent_path();
  std::error_code status;
  if (!folder.empty() && !std::filesystem::is_directory(folder, status)) {
    throw Error(file + ": cannot write it: the folder '" + folder.string() + "' does not exist (mkdir -p " +
                folder.string() + ")");
  }
  // libzip itself writes to its own temporary beside `temporary` and renames it into place. The
  // name is this process's and this call's: writer threads commit archives side by side.
  static std::atomic<uint64_t> commits{0};
  const std::filesystem::path temporary =
      path_.string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(commits++);
  const std::string temp = temporary.string();
  // One archive at a time through libzip: with four writer threads, zip_open of a fresh name
  // once failed with "Read-only archive" in a CI run (the cause is not found). The fsyncs, where
  // most of a writer's time goes, stay outside the lock.
  static std::mutex libzip;
  std::unique_lock lock(libzip);
  int code = 0;
  zip_t* zip = zip_open(temp.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
  if (zip == nullptr) {
    zip_error_t error;
    zip_error_init_with_code(&error, code);
    const std::string text = zip_error_strerror(&error);
    zip_error_fini(&error);
    throw Error("cannot create " + temp + " (to write " + file + "): " + text);
  }
  auto abandon = [&](const std::string& what) {
    const std::string text = what + ": " + zip_strerror(zip);
    zip_discard(zip);
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw Error("cannot write " + file + ": " + text);
  };
  const zip_int32_t method = compression_ == NpzCompression::deflate ? ZIP_CM_DEFLATE : ZIP_CM_STORE;
  for (const auto& member : members_) {
    // The images stay alive in members_ until zip_close has read them: no copy.
    zip_source_t* source = zip_source_buffer(zip, member.image.data(), member.image.size(), 0);
    if (source == nullptr) abandon("array '" + member.name + "'");
    const std::string entry = member.name + ".npy";
    const zip_int64_t index = zip_file_add(zip, entry.c_str(), source, ZIP_FL_ENC_UTF_8);
    if (index < 0) {
      zip_source_free(source);
      abandon("array '" + member.name + "'");
    }
    if (zip_set_file_compression(zip, static_cast<zip_uint64_t>(index), method, 0) != 0) {
      abandon("array '" + member.name + "'");
    }
    // A fixed time (1980-01-01 00:00, the zip format's epoch; as numpy's savez writes it), not
    // the clock's: the same arrays give the same bytes.
    constexpr zip_uint16_t kDosTime = 0, kDosDate = (0 << 9) | (1 << 5) | 1;
    if (zip_file_set_dostime(zip, static_cast<zip_uint64_t>(index), kDosTime, kDosDate, 0) != 0) {
      abandon("array '" + member.name + "'");
    }
  }
  if (zip_close(zip) != 0) abandon("closing the archive");
  lock.unlock();
  std::error_code error;
  try {
    weights::sync_file(temporary);
  } catch (const Error&) {
    std::filesystem::remove(temporary, error);
    throw;
  }
  std::filesystem::rename(temporary, path_, error);
  if (error) {
    std::error_code ignored;
    std::filesystem::remove(temporary, ignored);
    throw Error("cannot rename " + temp + " to " + file + ": " + error.message());
  }
  weights::sync_parent_folder(path_);
  committed_ = true;
  members_.clear();  // the arrays are on disk now; free them
}

}  // namespace toho
