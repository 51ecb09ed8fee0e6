// libFuzzer target for the object files' layout checks (runtime/object/obj_layout_check.hpp,
// ply_layout_check.hpp), the parsers toho owns in front of assimp: every input goes through
// both checks, each of which must pass or raise one toho::Error. With TOHO_FUZZ_ASSIMP, an
// input that passes the check of its kind (PLY when it starts with "ply", else OBJ) is then
// imported as load_object does (runtime/object/mesh_import.hpp): assimp must neither crash nor
// hang on what the check let through. A crash, a sanitizer report, another exception, a hang
// or an allocation past -malloc_limit_mb is a finding.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>

#include "runtime/object/obj_layout_check.hpp"
#include "runtime/object/ply_layout_check.hpp"
#include "toho/error.hpp"
#ifdef TOHO_FUZZ_ASSIMP
#include "runtime/object/mesh_import.hpp"
#endif

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::span<const std::byte> file(reinterpret_cast<const std::byte*>(data), size);
  bool obj_ok = false;
  bool ply_ok = false;
  try {
    toho::object::check_obj_layout("fuzz.obj", file);
    obj_ok = true;
  } catch (const toho::Error&) {
  }
  try {
    toho::object::check_ply_layout("fuzz.ply", file);
    ply_ok = true;
  } catch (const toho::Error&) {
  }
#ifdef TOHO_FUZZ_ASSIMP
  const bool is_ply = size >= 3 && std::memcmp(data, "ply", 3) == 0;
  if (is_ply ? ply_ok : obj_ok) {
    try {
      (void)toho::object::import_object_file(
          is_ply ? "fuzz.ply" : "fuzz.obj", file,
          is_ply ? toho::object::ObjectFileFormat::ply : toho::object::ObjectFileFormat::obj);
    } catch (const toho::Error&) {
    }
  }
#else
  (void)obj_ok;
  (void)ply_ok;
#endif
  return 0;
}
