// `toho object`: describes an object (built-in or mesh file) as the engine sees it and, with
// --npz, writes its mesh and the surface points its BPS feature is computed from.
#include <algorithm>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli/commands.hpp"
#include "cli/option_reader.hpp"
#include "toho/toho.hpp"

namespace toho::cli {

const char* const kObjectHelp =
    "usage: toho object NAME|FILE [--scale S] [--npz FILE] [--force] [--json]\n"
    "  Describes an object: a built-in (mug, bottle, box, bowl, ball, crate) or an .obj/.ply mesh or point\n"
    "  cloud, with its 2048 surface samples (the points the goal net's BPS feature uses).\n"
    "  --scale  multiplies every coordinate (default 1)\n"
    "  --npz    write vertices (V,3), triangles (T,3), points (N,3) and radius as .npz\n"
    "  --force  overwrite an existing --npz file\n";

int object_command(const std::vector<std::string>& args) {
  std::string source, npz_path;
  ObjectLoadOptions options;
  bool force = false, json = false;
  OptionReader r("toho object", args);
  while (r.next()) {
    if (r.is("--scale")) {
      const std::string& text = r.value();
      size_t used = 0;
      try {
        options.scale = std::stof(text, &used);
      } catch (const std::exception&) {
        used = 0;
      }
      if (used != text.size() || !std::isfinite(options.scale) || options.scale <= 0) {
        throw UsageError("toho object: --scale must be a positive number, not '" + text + "'");
      }
    } else if (r.is("--npz")) {
      npz_path = r.value();
    } else if (r.is("--force")) {
      force = true;
    } else if (r.is("--json")) {
      json = true;
    } else if (!r.take_positional(source)) {
      throw UsageError("toho object: one object at a time, got '" + source + "' and '" + r.arg() + "'");
    }
  }
  if (source.empty()) throw UsageError("toho object: name a built-in object or a mesh file (see --help)");
  refuse_overwrite("toho object", npz_path, force);
  const auto names = builtin_object_names();
  const bool builtin = std::find(names.begin(), names.end(), source) != names.end();
  const ObjectShape shape = builtin ? builtin_object(source, options) : load_object(source, options);

  if (!npz_path.empty()) {
    using Shape = std::vector<uint64_t>;
    NpzWriter npz(npz_path, NpzCompression::deflate);
    npz.add("vertices", Shape{shape.vertex_count(), 3}, std::span<const float>(shape.vertices));
    npz.add("triangles", Shape{shape.triangle_count(), 3}, std::span<const uint32_t>(shape.triangles));
    npz.add("points", Shape{shape.point_count(), 3}, std::span<const float>(shape.points));
    npz.add("radius", Shape{}, std::span<const float>(&shape.radius, 1));
    npz.add_string("name", shape.name);
    npz.commit();
  }
  if (json) {
    nlohmann::json out = {
        {"object", shape.name},          {"vertices", shape.vertex_count()}, {"triangles", shape.triangle_count()},
        {"points", shape.point_count()}, {"radius", shape.radius},           {"warnings", shape.warnings}};
    if (!npz_path.empty()) out["npz"] = npz_path;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << "object: " << shape.name << "\n  " << shape.vertex_count() << " vertices, " << shape.triangle_count()
            << " triangles, " << shape.point_count() << " surface points, radius " << shape.radius << " m\n";
  for (const std::string& w : shape.warnings) std::cout << "  warning: " << w << "\n";
  if (!npz_path.empty()) std::cout << "wrote " << npz_path << "\n";
  return 0;
}

}  // namespace toho::cli
