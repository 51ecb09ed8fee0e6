#pragma once
// .npz archives: a zip of .npy members named NAME.npy, as np.savez (stored) and
// np.savez_compressed (deflate) write them; ZIP64 included. SMPL-X body files are read with
// NpzReader, motion exports (AMASS-style) written with NpzWriter. Zip and deflate are libzip's.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "toho/npy.hpp"

namespace toho {

class NpzReader {
 public:
  // Opens the archive and checks its directory, not the members' contents. Throws toho::Error
  // naming the path when it cannot be opened, is not a zip (or is truncated), has no members or
  // names a member twice.
  static NpzReader open(const std::filesystem::path& path);
  NpzReader(NpzReader&&) noexcept;
  NpzReader& operator=(NpzReader&&) noexcept;
  ~NpzReader();

  // Member names in archive order without ".npy" (as np.load's .files; a member that is not
  // NAME.npy keeps its whole name).
  std::vector<std::string> names() const;
  // `name` is "shapedirs" or "shapedirs.npy", here and below.
  bool contains(std::string_view name) const;
  // The member's .npy header. Inflates only the header's bytes, so that object arrays and large
  // members are cheap to inspect or skip.
  NpyHeader header(std::string_view name);
  // The whole array, checked: the header's shape x dtype against the member's size in the zip
  // directory, and the size and CRC of what libzip inflates. An object array comes back with
  // its header and no data (its pickle is not read). A missing member is an error naming the
  // member and the file and listing what is there.
  NpyArray read(std::string_view name);
  // As read(), but refuses (naming the member, before inflating anything past the header) an
  // array whose data is over `max_bytes`: a small file can declare gigabytes that inflate from
  // zeros (a zip bomb), and its directory's sizes are consistent with that.
  NpyArray read(std::string_view name, uint64_t max_bytes);
  // The first `rows` entries along axis 0 of a C-order array (shape[0] becomes `rows`), reading
  // nothing after them: frame 0 of a long motion costs one frame. Throws for a Fortran-order or
  // object array, or one with fewer rows.
  NpyArray read_leading(std::string_view name, uint64_t rows);
  const std::filesystem::path& path() const;

 private:
  struct Archive;
  explicit NpzReader(std::unique_ptr<Archive> archive);
  std::unique_ptr<Archive> archive_;
};

enum class NpzCompression { stored, deflate };  // np.savez, np.savez_compressed

// Collects arrays (copied at add()) and writes them on commit(). numpy reads the result with
// np.load and no allow_pickle: every member is a plain .npy array, no object arrays.
class NpzWriter {
 public:
  explicit NpzWriter(std::filesystem::path path, NpzCompression compression = NpzCompression::stored);
  // Without commit() nothing has been written: no file and no temporary is left behind.
  ~NpzWriter();
  NpzWriter(const NpzWriter&) = delete;
  NpzWriter& operator=(const NpzWriter&) = delete;
  NpzWriter(NpzWriter&&) noexcept;
  NpzWriter& operator=(NpzWriter&&) noexcept;

  // C-order arrays: '<f4', '<f8', '<i8', '<u4', '<i4'. values.size() must equal the product of
  // the shape (an empty shape is a 0-d array, one value). Names must be new, non-empty and hold
  // no '/' (the member is NAME.npy).
  void add(std::string_view name, std::span<const uint64_t> shape, std::span<const float> values);
  void add(std::string_view name, std::span<const uint64_t> shape, std::span<const double> values);
  void add(std::string_view name, std::span<const uint64_t> shape, std::span<const int64_t> values);
  void add(std::string_view name, std::span<const uint64_t> shape, std::span<const uint32_t> values);
  void add(std::string_view name, std::span<const uint64_t> shape, std::span<const int32_t> values);
  // Any array as it is: its dtype (not object) and its order, C or Fortran.
  void add(std::string_view name, const NpyArray& array);
  // A 0-d '<U<n>' string, as np.savez writes np.array('smplx'); `utf8` must be valid UTF-8.
  void add_string(std::string_view name, std::string_view utf8);

  // Writes the archive atomically: a temporary file in the same directory, then a rename over
  // the path. Once only; add() after it is an error.
  void commit();
  const std::filesystem::path& path() const { return path_; }

 private:
  void add_member(std::string_view name, const NpyHeader& header, std::span<const std::byte> data);

  struct Member {
    std::string name;  // without ".npy"
    std::vector<std::byte> image;
  };
  std::filesystem::path path_;
  NpzCompression compression_;
  std::vector<Member> members_;
  bool committed_ = false;
};

}  // namespace toho
