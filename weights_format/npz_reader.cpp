// Reading .npz archives (include/toho/npz.hpp) on libzip, over a memory map of the file.
#include <zip.h>

#include <algorithm>
#include <set>

#include "toho/error.hpp"
#include "toho/npz.hpp"
#include "weights_format/mapped_file.hpp"

namespace toho {
namespace {

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw Error(where + ": " + what); }

std::string zip_error_text(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string text = zip_error_strerror(&error);
  zip_error_fini(&error);
  return text;
}

constexpr std::string_view kNpy = ".npy";

std::string short_name(const std::string& name) {
  const bool npy = name.size() > kNpy.size() && name.compare(name.size() - kNpy.size(), kNpy.size(), kNpy) == 0;
  return npy ? name.substr(0, name.size() - kNpy.size()) : name;
}

// zlib's deflate expands at most about 1032:1; a directory entry claiming more is a lie that
// would make us allocate for data that cannot be there.
constexpr uint64_t kMaxDeflateRatio = 1032;

struct Member {
  std::string name;       // in the zip: "shapedirs.npy"
  std::string shortname;  // "shapedirs"
  zip_uint64_t index = 0;
  uint64_t size = 0;  // uncompressed, from the zip directory
  uint64_t compressed = 0;
  uint16_t method = 0;
  bool encrypted = false;
};

}  // namespace

struct NpzReader::Archive {
  explicit Archive(const std::filesystem::path& p) : path(p), file(p.string()), mapping(file) {}
  ~Archive() {
    if (zip != nullptr) zip_discard(zip);  // before the mapping it reads goes away
  }
  Archive(const Archive&) = delete;
  Archive& operator=(const Archive&) = delete;

  const Member* lookup(std::string_view name) const {
    for (const auto& m : members) {
      if (m.name == name) return &m;
    }
    for (const auto& m : members) {
      if (m.shortname == name) return &m;
    }
    return nullptr;
  }
  const Member& find(std::string_view name) const {
    if (const Member* m = lookup(name)) return *m;
    std::string list;
    constexpr size_t kListed = 40;
    for (size_t i = 0; i < members.size() && i < kListed; ++i) list += (i > 0 ? ", " : "") + members[i].shortname;
    if (members.size() > kListed) list += ", ... (" + std::to_string(members.size() - kListed) + " more)";
    fail(file, "has no member '" + std::string(name) + "' (it has: " + list + ")");
  }
  std::string where(const Member& m) const { return file + ": member '" + m.name + "'"; }

  std::filesystem::path path;
  std::string file;  // the path as every message starts
  weights::MappedFile mapping;
  zip_t* zip = nullptr;
  std::vector<Member> members;
};

namespace {

// One member being inflated. Every libzip failure (a CRC mismatch, a bad deflate stream, a size
// that disagrees with the directory) becomes "...: member '...': corrupt zip data: ...".
class MemberStream {
 public:
  MemberStream(zip_t* zip, const Member& member, std::string where) : member_(member), where_(std::move(where)) {
    if (member.encrypted) fail(where_, "is encrypted; only unencrypted archives are read");
    if (member.method != ZIP_CM_STORE && member.method != ZIP_CM_DEFLATE) {
      fail(where_, "uses zip compression method " + std::to_string(member.method) +
                       "; only stored (0) and deflate (8), which numpy writes, are read");
    }
    if (member.method == ZIP_CM_STORE && member.size != member.compressed) {
      fail(where_, "corrupt zip data: the zip directory gives " + std::to_string(member.size) + " bytes stored in " +
                       std::to_string(member.compressed));
    }
    uint64_t limit = 0;
    if (member.method == ZIP_CM_DEFLATE &&
        (__builtin_mul_overflow(member.compressed, kMaxDeflateRatio, &limit) || member.size > limit + 1024)) {
      fail(where_, "corrupt zip data: the zip directory gives " + std::to_string(member.size) +
                       " bytes inflated from " + std::to_string(member.compressed) + ", more than deflate can expand");
    }
    file_ = zip_fopen_index(zip, member.index, 0);
    if (file_ == nullptr) fail(where_, std::string("cannot be opened: ") + zip_strerror(zip));
  }
  ~MemberStream() {
    if (file_ != nullptr) zip_fclose(file_);
  }
  MemberStream(const MemberStream&) = delete;
  MemberStream& operator=(const MemberStream&) = delete;

  uint64_t position() const { return position_; }

  // Exactly out.size() bytes, which the caller has checked against the directory's size.
  void read(std::span<std::byte> out) {
    size_t done = 0;
    while (done < out.size()) {
      const zip_int64_t n = zip_fread(file_, out.data() + done, out.size() - done);
      if (n < 0) fail(where_, std::string("corrupt zip data: ") + zip_file_strerror(file_));
      if (n == 0) {
        fail(where_, "corrupt zip data: it ends after " + std::to_string(position_ + done) + " of the " +
                         std::to_string(member_.size) + " bytes the zip directory gives (truncated?)");
      }
      done += static_cast<size_t>(n);
    }
    position_ += done;
  }

  // After the last byte: libzip compares the CRC and the size with the directory when it
  // reaches the end of the member, so read once more and expect the end.
  void finish() {
    std::byte extra[1];
    const zip_int64_t n = zip_fread(file_, extra, 1);
    if (n < 0) fail(where_, std::string("corrupt zip data: ") + zip_file_strerror(file_));
    if (n > 0) {
      fail(where_, "corrupt zip data: it inflates to more than the " + std::to_string(member_.size) +
                       " bytes the zip directory gives");
    }
    const int status = zip_fclose(file_);
    file_ = nullptr;
    if (status != 0) fail(where_, "corrupt zip data: " + zip_error_text(status));
  }

 private:
  const Member& member_;
  std::string where_;
  zip_file_t* file_ = nullptr;
  uint64_t position_ = 0;
};

// Inflates the member's .npy header and parses it; the stream is left at the first data byte.
NpyHeader read_header(MemberStream& stream, const Member& member, const std::string& where, size_t* data_offset) {
  std::vector<std::byte> bytes(static_cast<size_t>(std::min<uint64_t>(member.size, 12)));
  stream.read(bytes);
  const size_t header_end = npy_header_bytes(bytes, where);
  // A header running past the member is reported by the parser from the bytes that exist.
  const size_t available = static_cast<size_t>(std::min<uint64_t>(header_end, member.size));
  const size_t first = bytes.size();
  bytes.resize(available);
  stream.read(std::span(bytes).subspan(first));
  return parse_npy_header(bytes, data_offset, where);
}

// A member opened for reading: its .npy header parsed, the stream at the first data byte.
struct OpenedMember {
  OpenedMember(zip_t* zip, const Member& m, std::string w)
      : member(m), where(std::move(w)), stream(zip, m, where), header(read_header(stream, m, where, &offset)) {}

  // The data bytes the header gives, which must be what the member holds after it.
  uint64_t data_bytes() const {
    const uint64_t needed = header.data_bytes();
    const uint64_t present = member.size - offset;
    if (needed != present) {
      fail(where, "header says shape " + npy_shape_string(header.shape) + " of " + header.descr + " = " +
                      std::to_string(needed) + " bytes but " + std::to_string(present) + " bytes follow");
    }
    return needed;
  }

  const Member& member;
  std::string where;
  MemberStream stream;
  size_t offset = 0;  // bytes of the header (declared before `header`, which sets it)
  NpyHeader header;
};

}  // namespace

NpzReader::NpzReader(std::unique_ptr<Archive> archive) : archive_(std::move(archive)) {}
NpzReader::NpzReader(NpzReader&&) noexcept = default;
NpzReader& NpzReader::operator=(NpzReader&&) noexcept = default;
NpzReader::~NpzReader() = default;

NpzReader NpzReader::open(const std::filesystem::path& path) {
  auto archive = std::make_unique<Archive>(path);  // MappedFile names the path if it cannot open it
  const std::string& file = archive->file;
  const auto bytes = archive->mapping.bytes();
  zip_error_t error;
  zip_error_init(&error);
  zip_source_t* source = zip_source_buffer_create(bytes.data(), bytes.size(), 0, &error);
  if (source == nullptr) {
    const std::string text = zip_error_strerror(&error);
    zip_error_fini(&error);
    fail(file, "cannot read as a zip archive: " + text);
  }
  // ZIP_CHECKCONS: libzip also compares every local header with the central directory.
  archive->zip = zip_open_from_source(source, ZIP_RDONLY | ZIP_CHECKCONS, &error);
  if (archive->zip == nullptr) {
    zip_source_free(source);
    const int code = zip_error_code_zip(&error);
    const std::string text = zip_error_strerror(&error);
    zip_error_fini(&error);
    if (code == ZIP_ER_NOZIP) {
      fail(file, "is not a zip archive, or is truncated: no zip directory at its end (libzip: " + text + ")");
    }
    // ZIP_CHECKCONS makes libzip refuse duplicate names itself, without saying which.
    if (code == ZIP_ER_EXISTS) fail(file, "has two members with the same name (libzip: " + text + ")");
    fail(file, "is a corrupt or truncated zip archive (libzip: " + text + ")");
  }
  zip_error_fini(&error);

  const zip_int64_t entries = zip_get_num_entries(archive->zip, 0);
  std::set<std::string> names, shortnames;
  for (zip_int64_t i = 0; i < entries; ++i) {
    zip_stat_t st;
    zip_stat_init(&st);
    if (zip_stat_index(archive->zip, static_cast<zip_uint64_t>(i), 0, &st) != 0) {
      fail(file, "cannot read zip directory entry " + std::to_string(i) + ": " + zip_strerror(archive->zip));
    }
    constexpr zip_uint64_t kNeeded = ZIP_STAT_NAME | ZIP_STAT_SIZE | ZIP_STAT_COMP_SIZE | ZIP_STAT_COMP_METHOD;
    if ((st.valid & kNeeded) != kNeeded) fail(file, "zip directory entry " + std::to_string(i) + " is incomplete");
    Member member;
    member.name = st.name;
    if (!member.name.empty() && member.name.back() == '/') continue;  // a directory entry, not data
    member.shortname = short_name(member.name);
    member.index = static_cast<zip_uint64_t>(i);
    member.size = st.size;
    member.compressed = st.comp_size;
    member.method = st.comp_method;
    member.encrypted = (st.valid & ZIP_STAT_ENCRYPTION_METHOD) != 0 && st.encryption_method != ZIP_EM_NONE;
    if (!names.insert(member.name).second) fail(file, "has two members with the same name '" + member.name + "'");
    if (!shortnames.insert(member.shortname).second) {
      fail(file, "has two members that are both '" + member.shortname + "' (with and without .npy)");
    }
    archive->members.push_back(std::move(member));
  }
  if (archive->members.empty()) fail(file, "has no members: an empty archive (no arrays)");
  return NpzReader(std::move(archive));
}

std::vector<std::string> NpzReader::names() const {
  std::vector<std::string> out;
  out.reserve(archive_->members.size());
  for (const auto& m : archive_->members) out.push_back(m.shortname);
  return out;
}

bool NpzReader::contains(std::string_view name) const { return archive_->lookup(name) != nullptr; }

const std::filesystem::path& NpzReader::path() const { return archive_->path; }

NpyHeader NpzReader::header(std::string_view name) {
  const Member& member = archive_->find(name);
  return OpenedMember(archive_->zip, member, archive_->where(member)).header;
}

NpyArray NpzReader::read(std::string_view name) { return read(name, ~uint64_t{0}); }

NpyArray NpzReader::read(std::string_view name, uint64_t max_bytes) {
  const Member& member = archive_->find(name);
  OpenedMember m(archive_->zip, member, archive_->where(member));
  const std::string& where = m.where;
  NpyArray array;
  array.header = m.header;
  if (array.header.type == NpyType::object) return array;  // a pickle: skipped, not inflated
  const uint64_t needed = m.data_bytes();
  if (needed > max_bytes) {
    fail(where, "holds " + std::to_string(needed) + " bytes of data (shape " + npy_shape_string(array.header.shape) +
                    "), over the " + std::to_string(max_bytes) + "-byte limit for this array");
  }
  array.data.resize(static_cast<size_t>(needed));
  m.stream.read(array.data);
  m.stream.finish();
  return array;
}

NpyArray NpzReader::read_leading(std::string_view name, uint64_t rows) {
  const Member& member = archive_->find(name);
  OpenedMember m(archive_->zip, member, archive_->where(member));
  const std::string& where = m.where;
  NpyArray array;
  array.header = m.header;
  if (array.header.type == NpyType::object) fail(where, "is an object array; its rows cannot be read");
  if (array.header.fortran_order) fail(where, "is in Fortran order; its leading rows are not contiguous");
  if (array.header.shape.empty() || array.header.shape[0] < rows) {
    fail(where, "has shape " + npy_shape_string(array.header.shape) + ", fewer than the " + std::to_string(rows) +
                    " rows wanted");
  }
  const uint64_t all = m.data_bytes();
  const uint64_t row_bytes = array.header.shape[0] == 0 ? 0 : all / array.header.shape[0];
  array.header.shape[0] = rows;
  array.data.resize(static_cast<size_t>(rows * row_bytes));
  m.stream.read(array.data);  // the rest of the member is never inflated (so its CRC is not checked)
  return array;
}

}  // namespace toho
