#include "runtime/object/obj_layout_check.hpp"

#include "toho/error.hpp"

namespace toho::object {

void check_obj_layout(const std::string& where, std::span<const std::byte> file) {
  const auto* text = reinterpret_cast<const char*>(file.data());
  const size_t size = file.size();
  uint64_t line = 1;
  for (size_t i = 0; i < size;) {
    // At the start of a line: skip its indentation, then see whether it is a face.
    size_t j = i;
    while (j < size && (text[j] == ' ' || text[j] == '\t')) ++j;
    const bool face = j + 1 < size && text[j] == 'f' && (text[j + 1] == ' ' || text[j + 1] == '\t');
    uint64_t references = 0;
    bool in_token = false;
    size_t k = face ? j + 1 : j;
    for (; k < size && text[k] != '\n'; ++k) {
      if (!face) continue;
      const bool blank = text[k] == ' ' || text[k] == '\t' || text[k] == '\r';
      if (!blank && !in_token) ++references;
      in_token = !blank;
    }
    if (references > kMaxObjPolygonVertices) {
      throw Error(where + ": line " + std::to_string(line) + ": a face of " + std::to_string(references) +
                  " vertices, over the limit of " + std::to_string(kMaxObjPolygonVertices) + " per polygon");
    }
    i = k + 1;
    ++line;
  }
}

}  // namespace toho::object
