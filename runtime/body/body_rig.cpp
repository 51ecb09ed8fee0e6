#include "toho/body_rig.hpp"

#include <algorithm>
#include <cstring>
#include <numeric>
#include <vector>

#include "toho/error.hpp"

namespace toho {
namespace {

Tensor upload(Backend& backend, std::span<const float> values) {
  Tensor tensor = backend.create_tensor(values.size());
  backend.write(tensor, values);
  return tensor;
}

// Joint ids travel bit for bit in a float tensor (the kernels read uint words).
Tensor upload_words(Backend& backend, std::span<const uint32_t> words) {
  std::vector<float> floats(words.size());
  std::memcpy(floats.data(), words.data(), words.size_bytes());
  return upload(backend, floats);
}

}  // namespace

BodyRig::BodyRig(Backend& backend, const BodyModel& body) : backend_(backend), body_(body) {
  validate_body_model(body);
  if (body.shape_count != kBodyShapes) {
    throw Error("body model '" + body.name + "': the rig takes exactly " + std::to_string(kBodyShapes) +
                " shape directions, not " + std::to_string(body.shape_count));
  }
  joint_template_ = upload(backend, body.joint_template);
  joint_shapedirs_ = upload(backend, body.joint_shapedirs);
  markers_ = make_subset(body.markers.vertices());
  std::vector<uint32_t> all(body.vertex_count);
  std::iota(all.begin(), all.end(), 0u);
  mesh_ = make_subset(all);
}

BodyRig::Subset BodyRig::make_subset(std::span<const uint32_t> vertices) const {
  Subset subset;
  subset.vertices = static_cast<uint32_t>(vertices.size());
  std::vector<float> v_template, shapedirs, posedirs;
  for (uint32_t v : vertices) {
    v_template.insert(v_template.end(), &body_.v_template[3 * v], &body_.v_template[3 * v + 3]);
    const float* s = &body_.shapedirs[size_t{v} * 3 * kBodyShapes];
    shapedirs.insert(shapedirs.end(), s, s + 3 * kBodyShapes);
    if (!body_.posedirs.empty()) {
      const float* p = &body_.posedirs[size_t{v} * 3 * kPoseFeatures];
      posedirs.insert(posedirs.end(), p, p + 3 * kPoseFeatures);
    }
  }
  subset.v_template = upload(backend_, v_template);
  subset.shapedirs = upload(backend_, shapedirs);
  if (!posedirs.empty()) subset.posedirs = upload(backend_, posedirs);

  // Dense weights to a fixed number of influences: every non-zero weight is kept (no
  // truncation), so the blend equals the dense one; shorter lists are padded with zeros.
  for (uint32_t v : vertices) {
    const float* w = &body_.skin_weights[size_t{v} * kBodyJoints];
    const auto nonzero = std::count_if(w, w + kBodyJoints, [](float x) { return x != 0.0f; });
    subset.influences = std::max(subset.influences, static_cast<uint32_t>(nonzero));
  }
  subset.influences = std::max(subset.influences, 1u);
  std::vector<uint32_t> joints(size_t{subset.vertices} * subset.influences, 0);
  std::vector<float> weights(joints.size(), 0.0f);
  for (size_t i = 0; i < vertices.size(); ++i) {
    const float* w = &body_.skin_weights[size_t{vertices[i]} * kBodyJoints];
    uint32_t slot = 0;
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      if (w[j] == 0.0f) continue;
      joints[i * subset.influences + slot] = j;
      weights[i * subset.influences + slot] = w[j];
      ++slot;
    }
  }
  subset.influence_joints = upload_words(backend_, joints);
  subset.influence_weights = upload(backend_, weights);
  return subset;
}

Tensor BodyRig::blend_shapes(const Subset& subset, const Tensor& betas, uint32_t sequences) const {
  // shaped = β · shapedirs^T + v_template: shapedirs' (vertex, axis) rows are the linear op's W.
  LinearParams params;
  params.rows = sequences;
  params.in_features = kBodyShapes;
  params.out_features = subset.vertices * 3;
  Tensor shaped = backend_.create_tensor(size_t{sequences} * subset.vertices * 3);
  backend_.linear(params, {&betas, &subset.shapedirs, &subset.v_template, nullptr, &shaped});
  return shaped;
}

BodyShapes BodyRig::shape(const Tensor& betas, uint32_t sequences, bool with_mesh) const {
  if (sequences == 0) throw Error("body rig: shape needs at least one sequence");
  BodyShapes shapes;
  shapes.sequences = sequences;
  LinearParams params;
  params.rows = sequences;
  params.in_features = kBodyShapes;
  params.out_features = kBodyJoints * 3;
  shapes.rest_joints = backend_.create_tensor(size_t{sequences} * kBodyJoints * 3);
  backend_.linear(params, {&betas, &joint_shapedirs_, &joint_template_, nullptr, &shapes.rest_joints});
  shapes.markers = blend_shapes(markers_, betas, sequences);
  if (with_mesh) shapes.mesh = blend_shapes(mesh_, betas, sequences);
  return shapes;
}

Tensor BodyRig::skin(const Subset& subset, const Tensor& shaped, const BodyShapes& shapes,
                     std::span<const FramePiece> pieces, uint32_t rows, const Tensor& transforms,
                     const Tensor* pose_features) const {
  Tensor offsets;
  if (pose_features != nullptr) {
    LinearParams params;
    params.rows = rows;
    params.in_features = kPoseFeatures;
    params.out_features = subset.vertices * 3;
    params.has_bias = false;
    offsets = backend_.create_tensor(size_t{rows} * subset.vertices * 3);
    backend_.linear(params, {pose_features, &subset.posedirs, nullptr, nullptr, &offsets});
  }
  SkinParams params;
  params.pieces = pieces;
  params.rows = rows;
  params.sequences = shapes.sequences;
  params.vertices = subset.vertices;
  params.influences = subset.influences;
  params.pose_offsets = pose_features != nullptr;
  Tensor posed = backend_.create_tensor(size_t{rows} * subset.vertices * 3);
  backend_.skin(params, {&shaped, &subset.influence_joints, &subset.influence_weights,
                         pose_features != nullptr ? &offsets : nullptr, &transforms, &posed});
  return posed;
}

BodyFrames BodyRig::pose(const BodyShapes& shapes, std::span<const FramePiece> pieces, uint32_t rows,
                         const Tensor& rotations, const Tensor& translations, const BodyPoseOptions& options) const {
  if (options.mesh && !shapes.mesh.valid()) {
    throw Error("body rig: the mesh was asked for, but the shapes were blended without it (shape(..., with_mesh))");
  }
  BodyFrames frames;
  frames.rows = rows;
  frames.joints = backend_.create_tensor(size_t{rows} * kBodyJoints * 3);
  frames.transforms = backend_.create_tensor(size_t{rows} * kBodyJoints * 12);
  const bool correctives = !body_.posedirs.empty() && (options.markers || options.mesh);
  Tensor pose_features;
  if (correctives) pose_features = backend_.create_tensor(size_t{rows} * kPoseFeatures);
  ForwardKinematicsParams fk;
  fk.pieces = pieces;
  fk.rows = rows;
  fk.sequences = shapes.sequences;
  fk.parents = body_.parents;
  fk.pose_features = correctives;
  backend_.forward_kinematics(fk, {&rotations, &translations, &shapes.rest_joints, &frames.joints, &frames.transforms,
                                   correctives ? &pose_features : nullptr});
  const Tensor* features = correctives ? &pose_features : nullptr;
  if (options.markers)
    frames.markers = skin(markers_, shapes.markers, shapes, pieces, rows, frames.transforms, features);
  if (options.mesh) frames.mesh = skin(mesh_, shapes.mesh, shapes, pieces, rows, frames.transforms, features);
  return frames;
}

}  // namespace toho
