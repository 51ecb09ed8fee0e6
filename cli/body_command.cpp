// `toho body`: describes a body model and writes its mesh as skinned by the engine's kernels.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "cli/commands.hpp"
#include "cli/option_reader.hpp"
#include "toho/toho.hpp"
#include "weights_format/safetensors.hpp"

namespace toho::cli {

const char* const kBodyHelp =
    "usage: toho body [--body procedural|SMPLX_*.npz] [--markers FILE.json] [--betas B0,B1,...]\n"
    "                 [--pose rest|stand|demo] [--backend cpu|vulkan] [--obj FILE] [--npz FILE]\n"
    "                 [--force] [--json]\n"
    "  Describes a body model (vertices, joints, markers, shape directions) and, with --obj,\n"
    "  writes its mesh posed and skinned by the engine's FK and LBS kernels as Wavefront OBJ.\n"
    "  --body     the procedural default body (default) or a SMPL-X release .npz file\n"
    "  --markers  a marker JSON file overriding the SMPL-X defaults (docs/BODY.md)\n"
    "  --betas    up to 10 shape coefficients, comma-separated (the rest are 0)\n"
    "  --pose     a preset pose (default: rest)\n"
    "  --backend  which backend skins the mesh (default: cpu)\n"
    "  --npz      write the body model itself (template, shape directions, skin weights, joint\n"
    "             regression, parents, markers) as .npz for the training scripts (docs/TRAINING.md)\n"
    "  --force    overwrite an existing --obj file\n";

namespace {

std::vector<float> parse_betas(const std::string& text) {
  std::vector<float> betas = parse_floats(text, "toho body: --betas", 1, kBodyShapes);
  betas.resize(kBodyShapes, 0.0f);
  return betas;
}

std::string obj_text(const BodyModel& body, std::span<const float> vertices) {
  std::ostringstream out;
  out << "# toho body: " << body.name << ", " << body.vertex_count << " vertices, skinned by toho\n";
  out.precision(6);
  out << std::fixed;
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    out << "v " << vertices[3 * v] << " " << vertices[3 * v + 1] << " " << vertices[3 * v + 2] << "\n";
  }
  for (uint32_t t = 0; t < body.triangle_count(); ++t) {
    out << "f " << body.faces[3 * t] + 1 << " " << body.faces[3 * t + 1] + 1 << " " << body.faces[3 * t + 2] + 1
        << "\n";
  }
  return out.str();
}

// The rig as the training scripts read it (python/toho_train/body.py): float32 arrays in the
// SMPL-X layout, joints already regressed, markers as vertex ids with their names.
void write_body_npz(const BodyModel& body, const std::string& path) {
  using Shape = std::vector<uint64_t>;
  const uint64_t v = body.vertex_count, s = body.shape_count, j = kBodyJoints;
  NpzWriter npz(path, NpzCompression::deflate);
  npz.add("v_template", Shape{v, 3}, std::span<const float>(body.v_template));
  npz.add("faces", Shape{body.triangle_count(), 3}, std::span<const uint32_t>(body.faces));
  npz.add("shapedirs", Shape{v, 3, s}, std::span<const float>(body.shapedirs));
  if (!body.posedirs.empty()) npz.add("posedirs", Shape{v, 3, kPoseFeatures}, std::span<const float>(body.posedirs));
  npz.add("weights", Shape{v, j}, std::span<const float>(body.skin_weights));
  npz.add("joint_template", Shape{j, 3}, std::span<const float>(body.joint_template));
  npz.add("joint_shapedirs", Shape{j, 3, s}, std::span<const float>(body.joint_shapedirs));
  npz.add("parents", Shape{j}, std::span<const int32_t>(body.parents));
  const std::vector<uint32_t> ids = body.markers.vertices();
  npz.add("marker_vertices", Shape{ids.size()}, std::span<const uint32_t>(ids));
  std::string names;
  for (const std::string& name : body.markers.names()) names += (names.empty() ? "" : ",") + name;
  npz.add_string("marker_names", names);
  npz.add_string("gender", body.gender);
  npz.add_string("name", body.name);
  npz.commit();
}

}  // namespace

int body_command(const std::vector<std::string>& args) {
  std::string source = "procedural", pose_name = "rest", backend_name = "cpu", obj_path, npz_path;
  std::optional<std::filesystem::path> marker_file;
  std::vector<float> betas(kBodyShapes, 0.0f);
  bool force = false, json = false;
  OptionReader r("toho body", args);
  while (r.next()) {
    if (r.is("--body")) {
      source = r.value();
    } else if (r.is("--markers")) {
      marker_file = r.value();
    } else if (r.is("--betas")) {
      betas = parse_betas(r.value());
    } else if (r.is("--pose")) {
      pose_name = r.value();
      if (pose_name != "rest" && pose_name != "stand" && pose_name != "demo") {
        throw UsageError("toho body: --pose must be rest, stand or demo, not '" + pose_name + "'");
      }
    } else if (r.is("--backend")) {
      backend_name = r.value();
      if (backend_name != "cpu" && backend_name != "vulkan") {
        throw UsageError("toho body: --backend must be cpu or vulkan, not '" + backend_name + "'");
      }
    } else if (r.is("--obj")) {
      obj_path = r.value();
    } else if (r.is("--npz")) {
      npz_path = r.value();
    } else if (r.is("--force")) {
      force = true;
    } else if (r.is("--json")) {
      json = true;
    } else {
      r.unknown();
    }
  }
  if (marker_file && source == "procedural") throw UsageError("toho body: --markers applies to a SMPL-X --body file");
  for (const std::string& path : {obj_path, npz_path}) refuse_overwrite("toho body", path, force);

  BodyModel loaded;
  if (source != "procedural") loaded = load_smplx(source, {marker_file});
  const BodyModel& body = source == "procedural" ? procedural_body() : loaded;

  if (!obj_path.empty()) {
    std::unique_ptr<Context> context;
    std::unique_ptr<Backend> backend;
    if (backend_name == "vulkan") {
      context = Context::create();
      backend = make_vulkan_backend(*context);
    } else {
      backend = make_cpu_backend();
    }
    auto upload = [&](std::span<const float> values) {
      Tensor t = backend->create_tensor(values.size());
      backend->write(t, values);
      return t;
    };
    const BodyRig rig(*backend, body);
    const BodyShapes shapes = rig.shape(upload(betas), 1, true);
    const std::vector<FramePiece> pieces = {{0, 0, 1}};
    const BodyFrames frames =
        rig.pose(shapes, pieces, 1, upload(preset_pose(pose_name)), upload(std::vector<float>(3, 0.0f)), {false, true});
    std::vector<float> vertices(frames.mesh.size());
    backend->read(frames.mesh, vertices);
    const std::string text = obj_text(body, vertices);
    weights::write_file_atomically(obj_path, std::as_bytes(std::span(text)));
  }

  if (!npz_path.empty()) write_body_npz(body, npz_path);

  const auto names = body.markers.names();
  const auto ids = body.markers.vertices();
  if (json) {
    nlohmann::json out = {{"body", body.name},
                          {"gender", body.gender},
                          {"vertices", body.vertex_count},
                          {"triangles", body.triangle_count()},
                          {"joints", kBodyJoints},
                          {"shape_directions", body.shape_count},
                          {"pose_correctives", !body.posedirs.empty()}};
    for (size_t i = 0; i < ids.size(); ++i) out["markers"][names[i]] = ids[i];
    if (!obj_path.empty()) out["obj"] = obj_path;
    if (!npz_path.empty()) out["npz"] = npz_path;
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << "body: " << body.name << " (" << body.gender << ")\n"
            << "  " << body.vertex_count << " vertices, " << body.triangle_count() << " triangles, " << kBodyJoints
            << " joints, " << body.shape_count << " shape directions, "
            << (body.posedirs.empty() ? "no pose correctives" : "pose correctives") << "\n  markers:";
  for (size_t i = 0; i < ids.size(); ++i) std::cout << (i % 4 == 0 ? "\n    " : "  ") << names[i] << " " << ids[i];
  std::cout << "\n";
  if (!obj_path.empty()) std::cout << "wrote " << obj_path << " (pose " << pose_name << ", " << backend_name << ")\n";
  if (!npz_path.empty()) std::cout << "wrote " << npz_path << " (the body model)\n";
  return 0;
}

}  // namespace toho::cli
