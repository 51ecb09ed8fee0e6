// The .npy format (include/toho/npy.hpp): header parsing, serialization and conversions.
#include "toho/npy.hpp"

#include <algorithm>
#include <bit>
#include <cctype>
#include <cstring>
#include <limits>
#include <optional>
#include <string_view>

#include "toho/error.hpp"
#include "weights_format/dtype.hpp"
#include "weights_format/mapped_file.hpp"

namespace toho {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the .npy reader assumes a little-endian machine ('=' and '|')");

// numpy itself refuses headers over 10000 bytes by default; this parser is linear, so the limit
// only stops a hostile length field from making us read (or inflate) megabytes before failing.
constexpr size_t kMaxHeaderBytes = size_t{1} << 20;
constexpr std::string_view kMagic = "\x93NUMPY";

[[noreturn]] void fail(const std::string& where, const std::string& what) { throw Error(where + ": " + what); }

// Bytes as text for a message: printable ASCII as is, the rest as \xNN.
std::string printable(std::string_view text) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7f) {
      out += c;
    } else {
      out += "\\x";
      out += hex[u >> 4];
      out += hex[u & 15];
    }
  }
  return out;
}

struct TypeCode {
  NpyType type;
  uint32_t size;
};

std::optional<TypeCode> fixed_type(std::string_view code) {
  static constexpr std::pair<std::string_view, TypeCode> table[] = {
      {"f2", {NpyType::float16, 2}}, {"f4", {NpyType::float32, 4}}, {"f8", {NpyType::float64, 8}},
      {"i1", {NpyType::int8, 1}},    {"i2", {NpyType::int16, 2}},   {"i4", {NpyType::int32, 4}},
      {"i8", {NpyType::int64, 8}},   {"u1", {NpyType::uint8, 1}},   {"u2", {NpyType::uint16, 2}},
      {"u4", {NpyType::uint32, 4}},  {"u8", {NpyType::uint64, 8}},  {"b1", {NpyType::boolean, 1}},
      {"O", {NpyType::object, 8}},   {"O8", {NpyType::object, 8}},  // older numpy wrote '|O8'
  };
  for (const auto& [name, info] : table) {
    if (name == code) return info;
  }
  return std::nullopt;
}

// '<U<n>' and '|S<n>': n is the element length in code points or bytes.
std::optional<uint64_t> string_length(std::string_view digits) {
  if (digits.empty() || digits.size() > 10) return std::nullopt;
  uint64_t n = 0;
  for (char c : digits) {
    if (c < '0' || c > '9') return std::nullopt;
    n = n * 10 + static_cast<uint64_t>(c - '0');
  }
  return n;
}

constexpr std::string_view kSupported =
    "supported: f2 f4 f8 i1 i2 i4 i8 u1 u2 u4 u8 b1 U<n> S<n> O, byte order '<', '|' or '='";

TypeCode parse_descr(const std::string& descr, const std::string& where) {
  const std::string unsupported = "unsupported dtype '" + printable(descr) + "' (" + std::string(kSupported) + ")";
  if (descr.size() < 2) fail(where, unsupported);
  const char order = descr[0];
  if (order != '<' && order != '|' && order != '=' && order != '>') fail(where, unsupported);
  const std::string_view code = std::string_view(descr).substr(1);
  std::optional<TypeCode> info = fixed_type(code);
  if (!info && (code[0] == 'U' || code[0] == 'S')) {
    const auto n = string_length(code.substr(1));
    const uint64_t unit = code[0] == 'U' ? 4 : 1;
    if (!n) fail(where, unsupported);
    if (*n * unit > std::numeric_limits<uint32_t>::max()) fail(where, "dtype '" + descr + "' has elements over 4 GiB");
    info = TypeCode{code[0] == 'U' ? NpyType::unicode : NpyType::bytes, static_cast<uint32_t>(*n * unit)};
  }
  if (!info) fail(where, unsupported);
  // Byte order means nothing for one-byte elements; for the rest only little-endian is read.
  const bool one_byte = info->type == NpyType::int8 || info->type == NpyType::uint8 || info->type == NpyType::boolean ||
                        info->type == NpyType::bytes || info->type == NpyType::object;
  if (order == '>' && !one_byte) {
    fail(where, "big-endian dtype '" + descr +
                    "' is not supported (only little-endian '<'; convert with "
                    "a.astype(a.dtype.newbyteorder('<')))");
  }
  return *info;
}

// The strict parser of numpy's header: a dict literal with exactly the keys 'descr' (a string),
// 'fortran_order' (True or False) and 'shape' (a tuple of non-negative integers), any order,
// optional trailing comma, whitespace anywhere between tokens, nothing else.
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& where) : text_(text), where_(where) {}

  NpyHeader parse() {
    NpyHeader header;
    bool have_descr = false, have_order = false, have_shape = false;
    skip_space();
    if (at_end()) error("header is empty (no dict)");
    if (peek() != '{') error("header is not a dict literal (it starts with '" + next_token() + "')");
    ++pos_;
    for (;;) {
      skip_space();
      if (peek_or_end() == '}') {
        ++pos_;
        break;
      }
      if (peek_or_end() != '\'' && peek_or_end() != '"')
        error("header dict key is not a string: '" + next_token() + "'");
      const std::string key = parse_string();
      skip_space();
      expect(':', "after key '" + key + "'");
      skip_space();
      bool* seen = nullptr;
      if (key == "descr") {
        seen = &have_descr;
        if (peek_or_end() == '[') error("structured dtype (a list of fields) is not supported");
        if (peek_or_end() != '\'' && peek_or_end() != '"') error("'descr' is not a string: '" + next_token() + "'");
        header.descr = parse_string();
      } else if (key == "fortran_order") {
        seen = &have_order;
        const std::string word = next_token();
        if (word != "True" && word != "False") error("'fortran_order' must be True or False, not '" + word + "'");
        pos_ += word.size();
        header.fortran_order = word == "True";
      } else if (key == "shape") {
        seen = &have_shape;
        header.shape = parse_shape();
      } else {
        error("header has an unknown key '" + printable(key) +
              "' (numpy writes only 'descr', 'fortran_order', 'shape')");
      }
      if (*seen) error("header names key '" + key + "' twice");
      *seen = true;
      skip_space();
      const char next = peek_or_end();
      if (next == ',') {
        ++pos_;
      } else if (next == '}') {
        ++pos_;
        break;
      } else {
        error("expected ',' or '}' after the value of '" + key + "', found '" + next_token() + "'");
      }
    }
    skip_space();
    if (!at_end()) error("unexpected '" + next_token() + "' after the header dict");
    for (const auto& [have, name] :
         {std::pair{have_descr, "descr"}, {have_order, "fortran_order"}, {have_shape, "shape"}}) {
      if (!have) error(std::string("header has no '") + name + "' key");
    }
    const TypeCode type = parse_descr(header.descr, where_);
    header.type = type.type;
    header.item_size = type.size;
    return header;
  }

 private:
  [[noreturn]] void error(const std::string& what) const { fail(where_, what); }
  bool at_end() const { return pos_ >= text_.size(); }
  char peek() const { return text_[pos_]; }
  // Running out of header where a token is due is always the same mistake.
  char peek_or_end() const {
    if (at_end()) error("header ends before the dict is closed (unterminated header)");
    return peek();
  }
  void skip_space() {
    while (!at_end() && (peek() == ' ' || peek() == '\t' || peek() == '\n' || peek() == '\r')) ++pos_;
  }
  void expect(char c, const std::string& context) {
    if (peek_or_end() != c) error(std::string("expected '") + c + "' " + context + ", found '" + next_token() + "'");
    ++pos_;
  }
  // The word or character at the cursor, for messages and keywords.
  std::string next_token() const {
    if (at_end()) return "end of header";
    size_t end = pos_;
    while (end < text_.size() && end - pos_ < 20 &&
           (std::isalnum(static_cast<unsigned char>(text_[end])) || text_[end] == '_' || text_[end] == '-')) {
      ++end;
    }
    if (end == pos_) end = pos_ + 1;
    return printable(text_.substr(pos_, end - pos_));
  }
  std::string parse_string() {
    const char quote = text_[pos_++];
    const size_t begin = pos_;
    for (;;) {
      const char c = peek_or_end();
      if (c == '\\') error("escape sequences in header strings are not supported");
      if (c == '\n') error("header string is not closed on its line (unterminated header)");
      ++pos_;
      if (c == quote) return std::string(text_.substr(begin, pos_ - 1 - begin));
    }
  }
  uint64_t parse_dim() {
    if (peek() == '-') {
      ++pos_;
      error("shape entry -" + next_token() + " is negative");
    }
    if (peek() < '0' || peek() > '9') error("shape entry '" + next_token() + "' is not a non-negative integer");
    uint64_t value = 0;
    const size_t begin = pos_;
    bool overflow = false;
    while (!at_end() && peek() >= '0' && peek() <= '9') {
      overflow = overflow || __builtin_mul_overflow(value, uint64_t{10}, &value) ||
                 __builtin_add_overflow(value, static_cast<uint64_t>(peek() - '0'), &value);
      ++pos_;
    }
    if (overflow) error("shape entry " + std::string(text_.substr(begin, pos_ - begin)) + " is too large (over 2^64)");
    if (!at_end() && peek() == 'L') ++pos_;  // Python 2 long literal (3L); numpy reads these too
    return value;
  }
  std::vector<uint64_t> parse_shape() {
    if (peek_or_end() != '(') error("'shape' is not a tuple: '" + next_token() + "'");
    const size_t open = pos_++;
    std::vector<uint64_t> shape;
    bool trailing_comma = false;
    for (;;) {
      skip_space();
      if (peek_or_end() == ')') {
        ++pos_;
        break;
      }
      shape.push_back(parse_dim());
      skip_space();
      trailing_comma = false;
      if (peek_or_end() == ',') {
        ++pos_;
        trailing_comma = true;
      } else if (peek() != ')') {
        error("expected ',' or ')' in 'shape', found '" + next_token() + "'");
      }
    }
    // In Python "(3)" is the integer 3: a 1-d shape needs its comma.
    if (shape.size() == 1 && !trailing_comma) {
      error("'shape' is not a tuple: " + std::string(text_.substr(open, pos_ - open)) +
            " is an integer in Python; a 1-d shape is (n,)");
    }
    return shape;
  }

  std::string_view text_;
  const std::string& where_;
  size_t pos_ = 0;
};

std::string descr_of(const NpyHeader& header) {
  switch (header.type) {
    case NpyType::float16:
      return "<f2";
    case NpyType::float32:
      return "<f4";
    case NpyType::float64:
      return "<f8";
    case NpyType::int8:
      return "|i1";
    case NpyType::int16:
      return "<i2";
    case NpyType::int32:
      return "<i4";
    case NpyType::int64:
      return "<i8";
    case NpyType::uint8:
      return "|u1";
    case NpyType::uint16:
      return "<u2";
    case NpyType::uint32:
      return "<u4";
    case NpyType::uint64:
      return "<u8";
    case NpyType::boolean:
      return "|b1";
    case NpyType::unicode:
      if (header.item_size % 4 != 0)
        throw Error("npy: a unicode item size must be a multiple of 4, not " + std::to_string(header.item_size));
      return "<U" + std::to_string(header.item_size / 4);
    case NpyType::bytes:
      return "|S" + std::to_string(header.item_size);
    case NpyType::object:
      break;
  }
  throw Error("npy: object arrays (pickles) cannot be written; numpy would need allow_pickle to read them");
}

uint32_t fixed_size(NpyType type) {
  switch (type) {
    case NpyType::int8:
    case NpyType::uint8:
    case NpyType::boolean:
      return 1;
    case NpyType::float16:
    case NpyType::int16:
    case NpyType::uint16:
      return 2;
    case NpyType::float32:
    case NpyType::int32:
    case NpyType::uint32:
      return 4;
    case NpyType::float64:
    case NpyType::int64:
    case NpyType::uint64:
    case NpyType::object:
      return 8;
    case NpyType::unicode:
    case NpyType::bytes:
      return 0;
  }
  return 0;
}

// Calls visit(c, f) for every element: c its C-order index, f where it sits in the file.
template <class Visit>
void for_each_element(const NpyHeader& header, uint64_t count, Visit visit) {
  const auto& shape = header.shape;
  if (!header.fortran_order || shape.size() < 2) {
    for (uint64_t i = 0; i < count; ++i) visit(i, i);
    return;
  }
  // Walk the C-order multi-index like an odometer, keeping the Fortran offset in step.
  const size_t rank = shape.size();
  std::vector<uint64_t> stride(rank, 1), index(rank, 0);
  for (size_t k = 1; k < rank; ++k) stride[k] = stride[k - 1] * shape[k - 1];  // bounded by count
  uint64_t f = 0;
  for (uint64_t c = 0; c < count; ++c) {
    visit(c, f);
    size_t k = rank - 1;
    ++index[k];
    f += stride[k];
    while (index[k] == shape[k] && k > 0) {
      f -= shape[k] * stride[k];
      index[k] = 0;
      --k;
      ++index[k];
      f += stride[k];
    }
  }
}

template <class T>
T load(const std::byte* p) {
  T value;
  std::memcpy(&value, p, sizeof(T));
  return value;
}

void check_data_size(const NpyArray& array, const std::string& where) {
  const uint64_t needed = array.header.data_bytes();
  if (array.data.size() != needed) {
    fail(where, "array holds " + std::to_string(array.data.size()) + " bytes but shape " +
                    npy_shape_string(array.header.shape) + " of " + array.header.descr + " needs " +
                    std::to_string(needed));
  }
}

void check_numeric(const NpyArray& array, const std::string& where, const char* wanted) {
  const auto type = array.header.type;
  if (type == NpyType::object) {
    fail(where, "is an object array (dtype '" + array.header.descr +
                    "', pickled Python objects); it cannot be read as " + wanted);
  }
  if (type == NpyType::unicode || type == NpyType::bytes) {
    fail(where, "is a string array (dtype '" + array.header.descr + "'), not numeric; it cannot be read as " + wanted);
  }
}

// Converts every element to Out in C order; decode(p, c) reads the element at p (c: its index).
template <class Out, class Decode>
std::vector<Out> gather(const NpyArray& array, const std::string& where, Decode decode) {
  check_data_size(array, where);
  const uint64_t count = array.header.count();
  std::vector<Out> out(count);
  const std::byte* data = array.data.data();
  const uint64_t item = array.header.item_size;
  for_each_element(array.header, count, [&](uint64_t c, uint64_t f) { out[c] = decode(data + f * item, c); });
  return out;
}

// Any numeric type to a floating-point Out.
template <class Out>
std::vector<Out> to_floating(const NpyArray& array, const std::string& where, const char* wanted) {
  check_numeric(array, where, wanted);
  auto as = [&](auto tag) {
    using In = decltype(tag);
    return gather<Out>(array, where, [](const std::byte* p, uint64_t) { return static_cast<Out>(load<In>(p)); });
  };
  switch (array.header.type) {
    case NpyType::float16:
      return gather<Out>(array, where, [](const std::byte* p, uint64_t) {
        return static_cast<Out>(weights::f16_to_f32(load<uint16_t>(p)));
      });
    case NpyType::float32:
      return as(float{});
    case NpyType::float64:
      return as(double{});
    case NpyType::int8:
      return as(int8_t{});
    case NpyType::int16:
      return as(int16_t{});
    case NpyType::int32:
      return as(int32_t{});
    case NpyType::int64:
      return as(int64_t{});
    case NpyType::uint8:
      return as(uint8_t{});
    case NpyType::uint16:
      return as(uint16_t{});
    case NpyType::uint32:
      return as(uint32_t{});
    case NpyType::uint64:
      return as(uint64_t{});
    case NpyType::boolean:
      return gather<Out>(array, where,
                         [](const std::byte* p, uint64_t) { return static_cast<Out>(load<uint8_t>(p) != 0); });
    default:
      break;
  }
  fail(where, "cannot convert dtype '" + array.header.descr + "' to " + wanted);
}

void append_utf8(std::string& out, uint32_t cp) {
  if (cp < 0x80) {
    out += static_cast<char>(cp);
  } else if (cp < 0x800) {
    out += static_cast<char>(0xc0 | (cp >> 6));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  } else if (cp < 0x10000) {
    out += static_cast<char>(0xe0 | (cp >> 12));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  } else {
    out += static_cast<char>(0xf0 | (cp >> 18));
    out += static_cast<char>(0x80 | ((cp >> 12) & 0x3f));
    out += static_cast<char>(0x80 | ((cp >> 6) & 0x3f));
    out += static_cast<char>(0x80 | (cp & 0x3f));
  }
}

}  // namespace

uint64_t NpyHeader::count() const {
  uint64_t n = 1;
  for (uint64_t d : shape) {
    if (__builtin_mul_overflow(n, d, &n))
      throw Error("npy: shape " + npy_shape_string(shape) + " has more than 2^64 elements");
  }
  return n;
}

uint64_t NpyHeader::data_bytes() const {
  uint64_t bytes = 0;
  if (__builtin_mul_overflow(count(), uint64_t{item_size}, &bytes)) {
    throw Error("npy: shape " + npy_shape_string(shape) + " of " + descr + " needs more than 2^64 bytes");
  }
  return bytes;
}

size_t npy_header_bytes(std::span<const std::byte> first_bytes, const std::string& where) {
  const auto* text = reinterpret_cast<const char*>(first_bytes.data());
  if (first_bytes.empty()) fail(where, "is empty (0 bytes), not a .npy file");
  const size_t shown = std::min<size_t>(first_bytes.size(), kMagic.size());
  if (std::string_view(text, shown) != kMagic.substr(0, shown)) {
    fail(where, "not a .npy file (it starts with \"" + printable(std::string_view(text, shown)) +
                    "\", not the magic \"\\x93NUMPY\")");
  }
  if (first_bytes.size() < 10) {
    fail(where, "has " + std::to_string(first_bytes.size()) + " bytes, too short for a .npy header");
  }
  const auto major = static_cast<uint8_t>(first_bytes[6]);
  const auto minor = static_cast<uint8_t>(first_bytes[7]);
  if (major < 1 || major > 3 || minor != 0) {
    fail(where, "unsupported .npy format version " + std::to_string(major) + "." + std::to_string(minor) +
                    " (1.0, 2.0 and 3.0 are read)");
  }
  size_t prefix = 10;
  uint64_t length = 0;
  if (major == 1) {
    length = load<uint16_t>(first_bytes.data() + 8);
  } else {
    if (first_bytes.size() < 12) {
      fail(where, "has " + std::to_string(first_bytes.size()) + " bytes, too short for a .npy " +
                      std::to_string(major) + ".0 header");
    }
    length = load<uint32_t>(first_bytes.data() + 8);
    prefix = 12;
  }
  if (length > kMaxHeaderBytes) fail(where, "header length " + std::to_string(length) + " is over the 1 MiB limit");
  return prefix + static_cast<size_t>(length);
}

NpyHeader parse_npy_header(std::span<const std::byte> bytes, size_t* data_offset, const std::string& where) {
  const size_t end = npy_header_bytes(bytes.first(std::min<size_t>(bytes.size(), 12)), where);
  const size_t prefix = static_cast<uint8_t>(bytes[6]) == 1 ? 10 : 12;
  if (end > bytes.size()) {
    fail(where, "header length " + std::to_string(end - prefix) + " runs past the end of the data (" +
                    std::to_string(bytes.size()) + " bytes)");
  }
  const std::string_view text(reinterpret_cast<const char*>(bytes.data()) + prefix, end - prefix);
  NpyHeader header = HeaderParser(text, where).parse();
  uint64_t count = 1, total = 0;
  bool overflow = false;
  for (uint64_t d : header.shape) overflow = overflow || __builtin_mul_overflow(count, d, &count);
  overflow = overflow || __builtin_mul_overflow(count, uint64_t{header.item_size}, &total);
  if (overflow && header.type != NpyType::object) {
    fail(where,
         "header says shape " + npy_shape_string(header.shape) + " of " + header.descr + ": more than 2^64 bytes");
  }
  if (overflow) fail(where, "header says shape " + npy_shape_string(header.shape) + ": more than 2^64 elements");
  if (data_offset != nullptr) *data_offset = end;
  return header;
}

NpyArray parse_npy(std::span<const std::byte> bytes, const std::string& where) {
  size_t offset = 0;
  NpyArray array;
  array.header = parse_npy_header(bytes, &offset, where);
  if (array.header.type == NpyType::object) return array;  // a pickle: nothing toho can read
  const uint64_t needed = array.header.data_bytes();
  const uint64_t present = bytes.size() - offset;
  if (needed != present) {
    fail(where, "header says shape " + npy_shape_string(array.header.shape) + " of " + array.header.descr + " = " +
                    std::to_string(needed) + " bytes but " + std::to_string(present) + " bytes follow");
  }
  const auto data = bytes.subspan(offset);
  array.data.assign(data.begin(), data.end());
  return array;
}

NpyArray read_npy(const std::filesystem::path& path) {
  const weights::MappedFile file(path.string());
  return parse_npy(file.bytes(), path.string());
}

std::vector<std::byte> serialize_npy(const NpyHeader& header, std::span<const std::byte> data) {
  const std::string descr = descr_of(header);
  const uint32_t size = fixed_size(header.type);
  if (size != 0 && size != header.item_size) {
    throw Error("npy: item size " + std::to_string(header.item_size) + " does not match " + descr);
  }
  NpyHeader checked = header;
  checked.descr = descr;
  if (data.size() != checked.data_bytes()) {
    throw Error("npy: " + std::to_string(data.size()) + " bytes of data for shape " + npy_shape_string(header.shape) +
                " of " + descr + " (needs " + std::to_string(checked.data_bytes()) + ")");
  }
  std::string dict = "{'descr': '" + descr + "', 'fortran_order': " + (header.fortran_order ? "True" : "False") +
                     ", 'shape': " + npy_shape_string(header.shape) + ", }";
  // numpy pads with spaces so that the data starts at a multiple of 64, then ends with '\n'.
  auto padded = [&](size_t prefix) { return dict.size() + 1 + (64 - (prefix + dict.size() + 1) % 64) % 64; };
  size_t prefix = 10;
  size_t length = padded(prefix);
  if (length > std::numeric_limits<uint16_t>::max()) {
    prefix = 12;
    length = padded(prefix);
  }
  std::vector<std::byte> image(prefix + length + data.size());
  std::memcpy(image.data(), kMagic.data(), kMagic.size());
  image[6] = std::byte{static_cast<uint8_t>(prefix == 10 ? 1 : 2)};
  image[7] = std::byte{0};
  if (prefix == 10) {
    const auto length16 = static_cast<uint16_t>(length);
    std::memcpy(image.data() + 8, &length16, 2);
  } else {
    const auto length32 = static_cast<uint32_t>(length);
    std::memcpy(image.data() + 8, &length32, 4);
  }
  std::string text = dict;
  text.resize(length - 1, ' ');
  text += '\n';
  std::memcpy(image.data() + prefix, text.data(), text.size());
  if (!data.empty()) std::memcpy(image.data() + prefix + length, data.data(), data.size());
  return image;
}

std::vector<float> npy_to_float(const NpyArray& array, const std::string& where) {
  return to_floating<float>(array, where, "float");
}

std::vector<double> npy_to_double(const NpyArray& array, const std::string& where) {
  return to_floating<double>(array, where, "double");
}

std::vector<int64_t> npy_to_int64(const NpyArray& array, const std::string& where) {
  check_numeric(array, where, "int64");
  auto as = [&](auto tag) {
    using In = decltype(tag);
    return gather<int64_t>(array, where,
                           [](const std::byte* p, uint64_t) { return static_cast<int64_t>(load<In>(p)); });
  };
  switch (array.header.type) {
    case NpyType::int8:
      return as(int8_t{});
    case NpyType::int16:
      return as(int16_t{});
    case NpyType::int32:
      return as(int32_t{});
    case NpyType::int64:
      return as(int64_t{});
    case NpyType::uint8:
      return as(uint8_t{});
    case NpyType::uint16:
      return as(uint16_t{});
    case NpyType::uint32:
      return as(uint32_t{});
    case NpyType::boolean:
      return as(uint8_t{});  // numpy stores bools as 0 and 1
    case NpyType::uint64:
      return gather<int64_t>(array, where, [&](const std::byte* p, uint64_t c) {
        const auto value = load<uint64_t>(p);
        if (value > static_cast<uint64_t>(std::numeric_limits<int64_t>::max())) {
          fail(where, "element " + std::to_string(c) + " is " + std::to_string(value) + ", over the int64 range");
        }
        return static_cast<int64_t>(value);
      });
    default:
      break;
  }
  fail(where, "has dtype '" + array.header.descr + "' (" + to_string(array.header.type) +
                  "); an integer or bool array is needed");
}

std::string npy_to_string(const NpyArray& array, const std::string& where) {
  const auto& header = array.header;
  if (header.type != NpyType::unicode && header.type != NpyType::bytes) {
    fail(where, "has dtype '" + header.descr + "' (" + to_string(header.type) + "), not a string ('<U' or '|S')");
  }
  if (header.count() != 1) {
    fail(where, "holds " + std::to_string(header.count()) + " strings (shape " + npy_shape_string(header.shape) +
                    "), not one");
  }
  check_data_size(array, where);
  std::string out;
  if (header.type == NpyType::bytes) {
    out.assign(reinterpret_cast<const char*>(array.data.data()), array.data.size());
    while (!out.empty() && out.back() == '\0') out.pop_back();
    return out;
  }
  size_t length = array.data.size() / 4;
  while (length > 0 && load<uint32_t>(array.data.data() + 4 * (length - 1)) == 0) --length;
  for (size_t i = 0; i < length; ++i) {
    const auto cp = load<uint32_t>(array.data.data() + 4 * i);
    if (cp > 0x10ffff || (cp >= 0xd800 && cp <= 0xdfff)) {
      fail(where, "string holds an invalid code point " + std::to_string(cp) + " at character " + std::to_string(i));
    }
    append_utf8(out, cp);
  }
  return out;
}

std::string to_string(NpyType type) {
  switch (type) {
    case NpyType::float16:
      return "float16";
    case NpyType::float32:
      return "float32";
    case NpyType::float64:
      return "float64";
    case NpyType::int8:
      return "int8";
    case NpyType::int16:
      return "int16";
    case NpyType::int32:
      return "int32";
    case NpyType::int64:
      return "int64";
    case NpyType::uint8:
      return "uint8";
    case NpyType::uint16:
      return "uint16";
    case NpyType::uint32:
      return "uint32";
    case NpyType::uint64:
      return "uint64";
    case NpyType::boolean:
      return "bool";
    case NpyType::unicode:
      return "unicode";
    case NpyType::bytes:
      return "bytes";
    case NpyType::object:
      return "object";
  }
  return "unknown";
}

std::string npy_shape_string(std::span<const uint64_t> shape) {
  std::string out = "(";
  for (size_t i = 0; i < shape.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(shape[i]);
  }
  if (shape.size() == 1) out += ",";
  return out + ")";
}

}  // namespace toho
