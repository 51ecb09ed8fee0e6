// ObjectShape from a file, from points or from a mesh: validated, sampled, warned about.
#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <system_error>

#include "runtime/object/mesh_import.hpp"
#include "runtime/object/obj_layout_check.hpp"
#include "runtime/object/object_checks.hpp"
#include "runtime/object/ply_layout_check.hpp"
#include "toho/error.hpp"
#include "toho/object.hpp"

namespace toho {
namespace {

// Far above any object mesh the goal net needs (a million triangles as OBJ is about 60 MB), and
// a bound on what assimp allocates for one file.
constexpr uintmax_t kMaxObjectFileBytes = uintmax_t(256) << 20;

void check_options(const std::string& where, const ObjectLoadOptions& options) {
  if (options.sample_count < 1 || options.sample_count > kMaxObjectSamples)
    throw Error(where + ": ObjectLoadOptions::sample_count must be in 1.." + std::to_string(kMaxObjectSamples) +
                ", not " + std::to_string(options.sample_count));
  if (!std::isfinite(options.scale) || !(options.scale > 0))
    throw Error(where + ": ObjectLoadOptions::scale must be a positive finite number, not " +
                std::to_string(options.scale));
}

void apply_scale(std::vector<float>& coordinates, float scale) {
  if (scale == 1.0f) return;
  for (float& c : coordinates) c *= scale;
}

ObjectShape shape_from_points(const std::string& where, std::string name, std::vector<float> points) {
  object::check_points(where, points);
  ObjectShape shape;
  shape.name = std::move(name);
  shape.points = std::move(points);
  shape.radius = object::max_distance_from_origin(shape.points);
  shape.warnings = object::placement_warnings(shape.name, shape.points);
  return shape;
}

ObjectShape shape_from_mesh(const std::string& where, std::string name, std::vector<float> vertices,
                            std::vector<uint32_t> triangles, const ObjectLoadOptions& options) {
  check_options(where, options);
  object::check_mesh(where, vertices, triangles);
  ObjectShape shape;
  shape.name = std::move(name);
  shape.points = sample_surface_points(vertices, triangles, options.sample_count, options.seed);
  shape.vertices = std::move(vertices);
  shape.triangles = std::move(triangles);
  shape.radius = object::max_distance_from_origin(shape.points);
  shape.warnings = object::placement_warnings(shape.name, shape.points);
  return shape;
}

std::string lowercase(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(), [](unsigned char c) { return char(std::tolower(c)); });
  return text;
}

std::vector<std::byte> read_object_file(const std::filesystem::path& path, const std::string& where) {
  std::error_code error;
  const std::filesystem::file_status status = std::filesystem::status(path, error);
  if (status.type() == std::filesystem::file_type::not_found) throw Error(where + ": cannot open: no such file");
  if (error) throw Error(where + ": cannot open: " + error.message());
  if (std::filesystem::is_directory(status)) throw Error(where + ": is a directory, not an object file");
  if (!std::filesystem::is_regular_file(status)) throw Error(where + ": is not a regular file");
  const uintmax_t size = std::filesystem::file_size(path, error);
  if (error) throw Error(where + ": cannot read its size: " + error.message());
  if (size > kMaxObjectFileBytes)
    throw Error(where + ": " + std::to_string(size >> 20) + " MiB is over the " +
                std::to_string(kMaxObjectFileBytes >> 20) + " MiB limit for an object file");
  if (size == 0) throw Error(where + ": the file is empty");

  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> file(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!file) throw Error(where + ": cannot open: " + std::strerror(errno));
  std::vector<std::byte> bytes(static_cast<size_t>(size));
  if (std::fread(bytes.data(), 1, bytes.size(), file.get()) != bytes.size())
    throw Error(where +
                ": cannot read it: " + (std::ferror(file.get()) ? std::strerror(errno) : "it got shorter while read"));
  return bytes;
}

}  // namespace

ObjectShape load_object(const std::filesystem::path& path, const ObjectLoadOptions& options) {
  const std::string where = path.string();
  const std::string extension = lowercase(path.extension().string());
  object::ObjectFileFormat format;
  if (extension == ".obj")
    format = object::ObjectFileFormat::obj;
  else if (extension == ".ply")
    format = object::ObjectFileFormat::ply;
  else
    throw Error(where + ": unsupported object format " +
                (extension.empty() ? std::string("(no extension)") : "'" + extension + "'") +
                "; toho reads .obj and .ply (a mesh, or vertices without faces as a point cloud)");
  check_options(where, options);

  const std::vector<std::byte> bytes = read_object_file(path, where);
  if (format == object::ObjectFileFormat::ply) object::check_ply_layout(where, bytes);
  if (format == object::ObjectFileFormat::obj) object::check_obj_layout(where, bytes);
  object::ImportedGeometry geometry = object::import_object_file(where, bytes, format);
  if (geometry.vertices.empty()) throw Error(where + ": the file has no vertices");

  // Coordinates are checked again after the scale: a finite one can overflow when scaled.
  apply_scale(geometry.vertices, options.scale);
  ObjectShape shape = geometry.triangles.empty()
                          ? shape_from_points(where, path.stem().string(), std::move(geometry.vertices))
                          : shape_from_mesh(where, path.stem().string(), std::move(geometry.vertices),
                                            std::move(geometry.triangles), options);
  shape.warnings.insert(shape.warnings.begin(), geometry.notes.begin(), geometry.notes.end());
  return shape;
}

ObjectShape object_from_points(std::string name, std::vector<float> points) {
  const std::string where = "object '" + name + "'";
  return shape_from_points(where, std::move(name), std::move(points));
}

ObjectShape object_from_mesh(std::string name, std::vector<float> vertices, std::vector<uint32_t> triangles,
                             const ObjectLoadOptions& options) {
  const std::string where = "object '" + name + "'";
  check_options(where, options);
  apply_scale(vertices, options.scale);
  return shape_from_mesh(where, std::move(name), std::move(vertices), std::move(triangles), options);
}

}  // namespace toho
