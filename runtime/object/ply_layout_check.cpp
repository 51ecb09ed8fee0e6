#include "runtime/object/ply_layout_check.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstring>
#include <optional>
#include <string_view>
#include <vector>

#include "toho/error.hpp"

namespace toho::object {
namespace {

// A header longer than this is not one (real headers are a few hundred bytes).
constexpr size_t kMaxHeaderBytes = 1 << 20;

enum class PlyFormat { ascii, binary_little_endian, binary_big_endian };

struct ScalarType {
  uint8_t bytes = 0;
  bool is_integer = false, is_signed = false;
};

struct PlyProperty {
  std::string name;
  ScalarType type;  // a list's item type
  bool is_list = false;
  ScalarType count_type;  // a list's count type
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

std::optional<ScalarType> scalar_type(std::string_view name) {
  if (name == "char" || name == "int8") return ScalarType{1, true, true};
  if (name == "uchar" || name == "uint8") return ScalarType{1, true, false};
  if (name == "short" || name == "int16") return ScalarType{2, true, true};
  if (name == "ushort" || name == "uint16") return ScalarType{2, true, false};
  if (name == "int" || name == "int32") return ScalarType{4, true, true};
  if (name == "uint" || name == "uint32") return ScalarType{4, true, false};
  if (name == "float" || name == "float32") return ScalarType{4, false, true};
  if (name == "double" || name == "float64") return ScalarType{8, false, true};
  return std::nullopt;
}

std::vector<std::string_view> split_words(std::string_view line) {
  std::vector<std::string_view> words;
  size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
    const size_t begin = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
    if (i > begin) words.push_back(line.substr(begin, i - begin));
  }
  return words;
}

// Header text as a one-line message shows it: at most 80 characters, other bytes as '?'.
std::string printable(std::string_view text) {
  std::string shown(text.substr(0, 80));
  for (char& c : shown)
    if (c < 0x20 || c > 0x7e) c = '?';
  return shown;
}

struct PlyHeader {
  PlyFormat format = PlyFormat::ascii;
  std::vector<PlyElement> elements;
  size_t data_begin = 0;
};

PlyHeader read_header(const std::string& where, std::string_view text) {
  PlyHeader header;
  bool has_format = false;
  size_t position = 0;
  for (bool first_line = true;; first_line = false) {
    const size_t end = text.find('\n', position);
    if (end == std::string_view::npos)
      throw Error(where + ": the PLY header has no end_header line (a truncated or corrupt file)");
    std::string_view line = text.substr(position, end - position);
    position = end + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    const std::vector<std::string_view> words = split_words(line);
    const auto bad_line = [&](const std::string& why) {
      return Error(where + ": PLY header line '" + printable(line) + "': " + why);
    };
    if (first_line) {
      if (words.size() != 1 || (words[0] != "ply" && words[0] != "PLY")) throw bad_line("the first line must be 'ply'");
      continue;
    }
    if (words.empty() || words[0] == "comment" || words[0] == "obj_info") continue;
    if (words[0] == "end_header") break;
    if (words[0] == "format") {
      if (words.size() >= 2 && words[1] == "ascii")
        header.format = PlyFormat::ascii;
      else if (words.size() >= 2 && words[1] == "binary_little_endian")
        header.format = PlyFormat::binary_little_endian;
      else if (words.size() >= 2 && words[1] == "binary_big_endian")
        header.format = PlyFormat::binary_big_endian;
      else
        throw bad_line("the format must be ascii, binary_little_endian or binary_big_endian");
      has_format = true;
    } else if (words[0] == "element") {
      if (words.size() != 3) throw bad_line("an element line is 'element <name> <count>'");
      PlyElement element;
      element.name = std::string(words[1]);
      const char* last = words[2].data() + words[2].size();
      const auto [rest, error] = std::from_chars(words[2].data(), last, element.count);
      if (error != std::errc() || rest != last)
        throw Error(where + ": PLY element '" + printable(element.name) + "' has count '" + printable(words[2]) +
                    "', not a non-negative integer");
      header.elements.push_back(std::move(element));
    } else if (words[0] == "property") {
      if (header.elements.empty()) throw bad_line("a property before any element");
      const bool is_list = words.size() >= 2 && words[1] == "list";
      if (is_list ? words.size() != 5 : words.size() != 3)
        throw bad_line("a property line is 'property <type> <name>' or 'property list <count type> <type> <name>'");
      PlyProperty property;
      property.name = std::string(words.back());
      property.is_list = is_list;
      for (size_t t = is_list ? 2 : 1; t + 1 < words.size(); ++t)
        if (!scalar_type(words[t]))
          throw Error(where + ": PLY property '" + printable(property.name) + "' has type '" + printable(words[t]) +
                      "', not a PLY type (char, uchar, short, ushort, int, uint, float, double or int8 .. float64)");
      property.type = *scalar_type(words[words.size() - 2]);
      if (is_list) {
        property.count_type = *scalar_type(words[2]);
        if (!property.count_type.is_integer)
          throw Error(where + ": PLY list '" + printable(property.name) + "' has count type '" + printable(words[2]) +
                      "', not an integer type");
      }
      header.elements.back().properties.push_back(std::move(property));
    } else {
      throw bad_line("not format, element, property, comment, obj_info or end_header");
    }
  }
  if (!has_format) throw Error(where + ": the PLY header has no format line");
  header.data_begin = position;
  return header;
}

void check_vertex_element(const std::string& where, const PlyHeader& header) {
  const auto vertex = std::find_if(header.elements.begin(), header.elements.end(),
                                   [](const PlyElement& e) { return e.name == "vertex"; });
  if (vertex == header.elements.end()) throw Error(where + ": the PLY header declares no 'vertex' element");
  if (vertex->count == 0) throw Error(where + ": the file has no vertices (PLY element vertex 0)");
  for (const char* axis : {"x", "y", "z"})
    if (std::none_of(vertex->properties.begin(), vertex->properties.end(),
                     [&](const PlyProperty& p) { return p.name == axis; }))
      throw Error(where + ": the PLY 'vertex' element has no '" + axis + "' property");
}

std::string instance_name(const PlyElement& element, uint64_t i) {
  return "'" + printable(element.name) + "' element " + std::to_string(i) + " of " + std::to_string(element.count);
}

// An element without properties takes no data, but assimp still allocates each instance.
void check_empty_element(const std::string& where, const PlyElement& element, size_t data_bytes) {
  if (element.count > data_bytes)
    throw Error(where + ": the PLY header declares " + std::to_string(element.count) + " '" + printable(element.name) +
                "' elements without properties, more than the file's data could describe");
}

// ASCII: one element instance per line (as assimp reads it), one value per scalar property; a
// list is its count and then that many values, all on the line.
void walk_ascii(const std::string& where, const PlyHeader& header, std::string_view data) {
  size_t position = 0;
  for (const PlyElement& element : header.elements) {
    if (element.properties.empty()) {
      check_empty_element(where, element, data.size());
      continue;
    }
    for (uint64_t i = 0; i < element.count; ++i) {
      if (position >= data.size())
        throw Error(where + ": the data ends before " + instance_name(element, i) + " (a truncated or corrupt file)");
      size_t end = data.find('\n', position);
      if (end == std::string_view::npos) end = data.size();
      std::string_view line = data.substr(position, end - position);
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      const std::vector<std::string_view> values = split_words(line);
      position = end + 1;
      size_t next = 0;
      for (const PlyProperty& property : element.properties) {
        if (next >= values.size())
          throw Error(where + ": the line of " + instance_name(element, i) + " ends after " +
                      std::to_string(values.size()) + (values.size() == 1 ? " value" : " values") + ", before its '" +
                      printable(property.name) + "' (a truncated or corrupt file)");
        if (!property.is_list) {
          ++next;
          continue;
        }
        const std::string_view count_text = values[next++];
        uint64_t count = 0;
        const char* last = count_text.data() + count_text.size();
        const auto [rest, error] = std::from_chars(count_text.data(), last, count);
        if (error != std::errc() || rest != last)
          throw Error(where + ": " + instance_name(element, i) + " has list count '" + printable(count_text) +
                      "' for '" + printable(property.name) + "', not a non-negative integer");
        if (count > values.size() - next)
          throw Error(where + ": " + instance_name(element, i) + " lists " + std::to_string(count) + " values for '" +
                      printable(property.name) + "', but its line has " + std::to_string(values.size() - next) +
                      " more");
        next += size_t(count);
      }
    }
  }
}

uint64_t read_unsigned(const std::byte* at, const ScalarType& type, bool big_endian) {
  uint64_t value = 0;
  for (uint8_t k = 0; k < type.bytes; ++k) {
    const uint8_t byte = std::to_integer<uint8_t>(at[big_endian ? k : type.bytes - 1 - k]);
    value = value << 8 | byte;
  }
  return value;
}

// Binary: fixed-size scalars; a list is its count in the count type, then count items.
void walk_binary(const std::string& where, const PlyHeader& header, std::span<const std::byte> data) {
  const bool big_endian = header.format == PlyFormat::binary_big_endian;
  size_t position = 0;
  for (const PlyElement& element : header.elements) {
    if (element.properties.empty()) {
      check_empty_element(where, element, data.size());
      continue;
    }
    for (uint64_t i = 0; i < element.count; ++i)
      for (const PlyProperty& property : element.properties) {
        const size_t head = property.is_list ? property.count_type.bytes : property.type.bytes;
        if (data.size() - position < head)
          throw Error(where + ": the data ends inside " + instance_name(element, i) + " (a truncated or corrupt file)");
        if (!property.is_list) {
          position += head;
          continue;
        }
        uint64_t count = read_unsigned(&data[position], property.count_type, big_endian);
        const uint64_t sign_bit = uint64_t(1) << (8 * property.count_type.bytes - 1);
        if (property.count_type.is_signed && (count & sign_bit) != 0)
          throw Error(where + ": " + instance_name(element, i) + " has a negative list count for '" +
                      printable(property.name) + "'");
        position += head;
        if (count > (data.size() - position) / property.type.bytes)
          throw Error(where + ": " + instance_name(element, i) + " lists " + std::to_string(count) + " values for '" +
                      printable(property.name) + "', past the end of the file (a truncated or corrupt file)");
        position += size_t(count) * property.type.bytes;
      }
  }
}

}  // namespace

void check_ply_layout(const std::string& where, std::span<const std::byte> file) {
  const std::string_view text(reinterpret_cast<const char*>(file.data()), file.size());
  if (!text.starts_with("ply") && !text.starts_with("PLY")) return;  // assimp names the bad magic
  const PlyHeader header = read_header(where, text.substr(0, std::min(text.size(), kMaxHeaderBytes)));
  check_vertex_element(where, header);
  if (header.format == PlyFormat::ascii)
    walk_ascii(where, header, text.substr(header.data_begin));
  else
    walk_binary(where, header, file.subspan(header.data_begin));
}

}  // namespace toho::object
