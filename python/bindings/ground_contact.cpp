#include "python/bindings/ground_contact.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "toho/error.hpp"

namespace toho::python {

GroundContact::GroundContact(const BodyModel& body) : backend_(make_cpu_backend()), rig_(*backend_, body) {}

std::array<float, 3> GroundContact::translation(const std::array<float, kBodyShapes>& betas,
                                                const std::vector<float>& pose_6d) {
  if (pose_6d.size() != 6 * kBodyJoints) {
    throw Error("the start pose has " + std::to_string(pose_6d.size()) + " values, expected " +
                std::to_string(6 * kBodyJoints));
  }
  std::vector<float> key(betas.begin(), betas.end());
  key.insert(key.end(), pose_6d.begin(), pose_6d.end());
  if (const auto known = lowest_.find(key); known != lowest_.end()) return {0.0f, -known->second, 0.0f};
  const auto upload = [&](std::span<const float> values) {
    Tensor t = backend_->create_tensor(values.size());
    backend_->write(t, values);
    return t;
  };
  const Tensor rot6d = upload(pose_6d);
  Tensor rotations = backend_->create_tensor(9 * kBodyJoints);
  backend_->rot6d_to_matrix({kBodyJoints}, {&rot6d, &rotations});
  const BodyShapes shapes = rig_.shape(upload(betas), 1, true);
  const std::vector<FramePiece> pieces = {{0, 0, 1}};
  const BodyFrames frames = rig_.pose(shapes, pieces, 1, rotations, upload(std::vector<float>(3, 0.0f)), {false, true});
  std::vector<float> vertices(frames.mesh.size());
  backend_->read(frames.mesh, vertices);
  float lowest = vertices.at(1);
  for (size_t v = 1; v < vertices.size(); v += 3) {
    if (!std::isfinite(vertices[v])) throw Error("the posed body is not finite (a degenerate 6D rotation?)");
    lowest = std::min(lowest, vertices[v]);
  }
  lowest_.emplace(std::move(key), lowest);
  return {0.0f, -lowest, 0.0f};
}

}  // namespace toho::python
