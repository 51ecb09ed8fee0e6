// What goes into the glTF export (write_glb, docs/EXPORTS.md): the shaped body skinned to the
// SMPL-X skeleton, the object, and the motion as one animation.
//
// Joint j is node j. Its rest transform is the translation J_j - J_parent (J_0 for the root)
// and no rotation, and its inverse bind matrix is translation(-J_j): a joint node rotated by
// R_j then reproduces SMPL-X's forward kinematics, G_j = G_parent · [R_j | J_j - J_parent],
// and glTF skinning (joint global · inverse bind) is SMPL-X's linear blend skinning.
#include <algorithm>
#include <array>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "runtime/export/export_input.hpp"
#include "runtime/export/glb_writer.hpp"
#include "runtime/math/motion_math.hpp"
#include "toho/error.hpp"
#include "toho/motion_export.hpp"
#include "weights_format/safetensors.hpp"

namespace toho {
namespace {

using exports::AccessorType;
using exports::BufferTarget;
using nlohmann::json;

constexpr uint32_t kInfluencesPerVertex = 4;  // JOINTS_0 / WEIGHTS_0 hold four
constexpr uint32_t kModeTriangles = 4, kModePoints = 0;

json material(const char* name, std::array<float, 4> colour, float roughness) {
  return {
      {"name", name},
      {"pbrMetallicRoughness", {{"baseColorFactor", colour}, {"metallicFactor", 0.0}, {"roughnessFactor", roughness}}}};
}

// Unit quaternions (x, y, z, w) of row-major rotations, each in the hemisphere of the one
// before: LINEAR rotation sampling interpolates the components, and q and -q between two
// frames would pass through the zero quaternion.
std::vector<float> quaternion_track(std::span<const float> rotations, uint64_t frames, uint64_t stride,
                                    uint64_t offset) {
  std::vector<float> out;
  out.reserve(frames * 4);
  runtime::Quaternion previous{0, 0, 0, 1};
  for (uint64_t f = 0; f < frames; ++f) {
    Matrix3 r;
    std::copy_n(rotations.begin() + static_cast<std::ptrdiff_t>(f * stride + offset), 9, r.begin());
    runtime::Quaternion q = runtime::quaternion_from_rotation(r);
    const float dot = q[0] * previous[0] + q[1] * previous[1] + q[2] * previous[2] + q[3] * previous[3];
    if (f > 0 && dot < 0) {
      for (float& c : q) c = -c;
    }
    out.insert(out.end(), q.begin(), q.end());
    previous = q;
  }
  return out;
}

uint32_t add_body_mesh(exports::GltfBuilder& gltf, const BodyModel& body, const exports::ShapedBody& shaped,
                       uint32_t body_material) {
  const std::vector<float> normals = exports::vertex_normals(shaped.vertices, body.faces);
  const exports::SkinInfluences skin = exports::top_skin_influences(body, kInfluencesPerVertex);
  json attributes = {{"POSITION", gltf.add_accessor(shaped.vertices, AccessorType::vec3, BufferTarget::vertices, true)},
                     {"NORMAL", gltf.add_accessor(normals, AccessorType::vec3, BufferTarget::vertices, false)},
                     {"JOINTS_0", gltf.add_accessor(std::span<const uint16_t>(skin.joints), AccessorType::vec4,
                                                    BufferTarget::vertices)},
                     {"WEIGHTS_0", gltf.add_accessor(skin.weights, AccessorType::vec4, BufferTarget::vertices, false)}};
  const uint32_t indices =
      gltf.add_accessor(std::span<const uint32_t>(body.faces), AccessorType::scalar, BufferTarget::indices);
  return gltf.append("meshes", {{"name", "body"},
                                {"primitives", json::array({{{"attributes", attributes},
                                                             {"indices", indices},
                                                             {"material", body_material},
                                                             {"mode", kModeTriangles}}})}});
}

// Triangles with normals, or a point cloud drawn as POINTS.
uint32_t add_object_mesh(exports::GltfBuilder& gltf, const ObjectShape& object, uint32_t object_material) {
  json primitive = {{"material", object_material}};
  if (object.is_point_cloud()) {
    primitive["attributes"] = {
        {"POSITION", gltf.add_accessor(object.points, AccessorType::vec3, BufferTarget::vertices, true)}};
    primitive["mode"] = kModePoints;
  } else {
    const std::vector<float> normals = exports::vertex_normals(object.vertices, object.triangles);
    primitive["attributes"] = {
        {"POSITION", gltf.add_accessor(object.vertices, AccessorType::vec3, BufferTarget::vertices, true)},
        {"NORMAL", gltf.add_accessor(normals, AccessorType::vec3, BufferTarget::vertices, false)}};
    primitive["indices"] =
        gltf.add_accessor(std::span<const uint32_t>(object.triangles), AccessorType::scalar, BufferTarget::indices);
    primitive["mode"] = kModeTriangles;
  }
  return gltf.append("meshes", {{"name", object.name}, {"primitives", json::array({primitive})}});
}

// A closed box with its origin at the middle of its bottom face: 4 vertices per face (flat
// normals), triangles counter-clockwise seen from outside.
uint32_t add_support_mesh(exports::GltfBuilder& gltf, const SupportBox& box, uint32_t support_material) {
  const float hx = 0.5f * (box.max[0] - box.min[0]), hz = 0.5f * (box.max[2] - box.min[2]);
  const float height = box.max[1] - box.min[1];
  std::vector<float> positions, normals;
  std::vector<uint32_t> indices;
  // Per face: its outward axis and sign; the corners walk (u, v) counter-clockwise around it.
  for (int axis = 0; axis < 3; ++axis) {
    for (const float sign : {-1.0f, 1.0f}) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      const auto first = static_cast<uint32_t>(positions.size() / 3);
      const float corners[4][2] = {{-1, -1}, {1, -1}, {1, 1}, {-1, 1}};
      for (const auto& c : corners) {
        std::array<float, 3> unit{};
        unit[axis] = sign, unit[u] = c[0] * sign, unit[v] = c[1];
        positions.insert(positions.end(), {unit[0] * hx, 0.5f * height * (unit[1] + 1.0f), unit[2] * hz});
        std::array<float, 3> n{};
        n[axis] = sign;
        normals.insert(normals.end(), n.begin(), n.end());
      }
      indices.insert(indices.end(), {first, first + 1, first + 2, first, first + 2, first + 3});
    }
  }
  json primitive = {
      {"attributes",
       {{"POSITION", gltf.add_accessor(positions, AccessorType::vec3, BufferTarget::vertices, true)},
        {"NORMAL", gltf.add_accessor(normals, AccessorType::vec3, BufferTarget::vertices, false)}}},
      {"indices", gltf.add_accessor(std::span<const uint32_t>(indices), AccessorType::scalar, BufferTarget::indices)},
      {"material", support_material},
      {"mode", kModeTriangles}};
  return gltf.append("meshes", {{"name", "support"}, {"primitives", json::array({primitive})}});
}

std::vector<std::byte> glb_image(const MotionExportInput& input) {
  const GeneratedMotion& m = *input.motion;
  const BodyModel& body = *input.body;
  const uint64_t frames = m.frames;
  const std::string name = input.name.empty() ? "motion" : input.name;
  const exports::ShapedBody shaped = exports::shape_body(body, input.betas);
  const std::vector<float> times = strictly_increasing_times(m.time);
  uint32_t nudged = 0;
  for (uint64_t f = 0; f < frames; ++f) nudged += times[f] != m.time[f] ? 1u : 0u;

  exports::GltfBuilder gltf;
  json& document = gltf.document();
  document["asset"] = {{"version", "2.0"},
                       {"generator", "toho-vk"},
                       {"extras",
                        {{"body", body.name},
                         {"gender", body.gender},
                         {"betas", input.betas},
                         {"frames", frames},
                         {"nudged_times", nudged}}}};

  // Skin-like and object colours that tell the two apart in any viewer.
  const uint32_t body_material = gltf.append("materials", material("body", {0.80f, 0.62f, 0.52f, 1.0f}, 0.7f));
  const uint32_t body_mesh = add_body_mesh(gltf, body, shaped, body_material);

  // Joint nodes 0..54 in SMPL-X order (parents precede children).
  std::vector<json> joints(kBodyJoints);
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    const int32_t parent = body.parents[j];
    std::array<float, 3> rest{};
    for (int k = 0; k < 3; ++k) {
      rest[k] = parent < 0 ? shaped.joints[3 * j + k] : shaped.joints[3 * j + k] - shaped.joints[3 * parent + k];
    }
    joints[j] = {{"name", kSmplxJointNames[j]}, {"translation", rest}};
    if (parent >= 0) joints[parent]["children"].push_back(j);
  }
  for (auto& joint : joints) gltf.append("nodes", std::move(joint));

  std::vector<float> inverse_binds;  // column-major 4x4: the last column is the translation
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    const float* jj = &shaped.joints[3 * j];
    inverse_binds.insert(inverse_binds.end(), {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, -jj[0], -jj[1], -jj[2], 1});
  }
  json skin_joints = json::array();
  for (uint32_t j = 0; j < kBodyJoints; ++j) skin_joints.push_back(j);
  const uint32_t skin = gltf.append(
      "skins",
      {{"name", "smplx"},
       {"inverseBindMatrices", gltf.add_accessor(inverse_binds, AccessorType::mat4, BufferTarget::none, false)},
       {"joints", skin_joints},
       {"skeleton", 0}});
  // The skinned mesh is a scene root beside the skeleton's root: glTF ignores a skinned mesh
  // node's own transform and the validator warns when it has a parent.
  const uint32_t body_node = gltf.append("nodes", {{"name", name + "_body"}, {"mesh", body_mesh}, {"skin", skin}});
  json scene_nodes = {body_node, 0};

  std::optional<uint32_t> object_node;
  if (input.object != nullptr) {
    const uint32_t object_material = gltf.append("materials", material("object", {0.15f, 0.45f, 0.85f, 1.0f}, 0.4f));
    const uint32_t object_mesh = add_object_mesh(gltf, *input.object, object_material);
    // At rest the object sits at its first frame's pose.
    const auto q0 = quaternion_track(m.object_rotation, 1, 9, 0);
    object_node = gltf.append(
        "nodes", {{"name", input.object->name},
                  {"mesh", object_mesh},
                  {"translation", std::vector<float>(m.object_translation.begin(), m.object_translation.begin() + 3)},
                  {"rotation", q0}});
    scene_nodes.push_back(*object_node);
  }
  // The support: static, its origin at the middle of its bottom face.
  if (input.support) {
    const SupportBox& box = *input.support;
    const uint32_t support_material = gltf.append("materials", material("support", {0.48f, 0.40f, 0.32f, 1.0f}, 0.8f));
    const std::vector<float> origin = {0.5f * (box.min[0] + box.max[0]), box.min[1], 0.5f * (box.min[2] + box.max[2])};
    scene_nodes.push_back(gltf.append(
        "nodes",
        {{"name", "support"}, {"mesh", add_support_mesh(gltf, box, support_material)}, {"translation", origin}}));
  }
  document["scenes"] = json::array({{{"name", name}, {"nodes", scene_nodes}}});
  document["scene"] = 0;

  // The animation: every joint's local rotation, the root's translation J_0 + transl, the
  // object's pose; all sampled at the frames' times, LINEAR.
  const uint32_t input_times = gltf.add_accessor(times, AccessorType::scalar, BufferTarget::none, true);
  json samplers = json::array(), channels = json::array();
  auto channel = [&](std::span<const float> values, AccessorType type, uint32_t node, const char* path) {
    const uint32_t output = gltf.add_accessor(values, type, BufferTarget::none, false);
    samplers.push_back({{"input", input_times}, {"output", output}, {"interpolation", "LINEAR"}});
    channels.push_back({{"sampler", samplers.size() - 1}, {"target", {{"node", node}, {"path", path}}}});
  };
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    channel(quaternion_track(m.rotations, frames, kBodyJoints * 9, j * 9), AccessorType::vec4, j, "rotation");
  }
  std::vector<float> root(frames * 3);
  for (uint64_t i = 0; i < frames * 3; ++i) root[i] = shaped.joints[i % 3] + m.translation[i];
  channel(root, AccessorType::vec3, 0, "translation");
  if (object_node) {
    channel(m.object_translation, AccessorType::vec3, *object_node, "translation");
    channel(quaternion_track(m.object_rotation, frames, 9, 0), AccessorType::vec4, *object_node, "rotation");
  }
  gltf.append("animations", {{"name", name}, {"samplers", samplers}, {"channels", channels}});
  return gltf.glb();
}

}  // namespace

void write_glb(const std::filesystem::path& path, const MotionExportInput& input) {
  exports::check_export_input(path, input);
  std::vector<std::byte> image;
  try {
    image = glb_image(input);
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
  weights::write_file_atomically(path.string(), image);
}

}  // namespace toho
