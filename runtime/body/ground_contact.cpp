// include/toho/ground_contact.hpp
#include "toho/ground_contact.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <span>
#include <string>

#include "toho/backend.hpp"
#include "toho/body_rig.hpp"
#include "toho/error.hpp"

namespace toho {

struct GroundContact::Impl {
  std::unique_ptr<Backend> backend = make_cpu_backend();
  BodyRig rig;
  std::map<std::vector<float>, float> lowest;  // (betas, pose) -> the lowest vertex's y at transl 0
  explicit Impl(const BodyModel& body) : rig(*backend, body) {}
  Tensor upload(std::span<const float> values) {
    Tensor t = backend->create_tensor(values.size());
    backend->write(t, values);
    return t;
  }
};

GroundContact::GroundContact(const BodyModel& body) : body_(body) {}
GroundContact::~GroundContact() = default;

std::array<float, 3> GroundContact::translation(const std::array<float, kBodyShapes>& betas,
                                                const std::vector<float>& pose_6d) {
  if (pose_6d.size() != 6 * kBodyJoints) {
    throw Error("the start pose has " + std::to_string(pose_6d.size()) + " values, expected " +
                std::to_string(6 * kBodyJoints));
  }
  std::vector<float> key(betas.begin(), betas.end());
  key.insert(key.end(), pose_6d.begin(), pose_6d.end());
  if (!impl_) impl_ = std::make_unique<Impl>(body_);
  const auto known = impl_->lowest.find(key);
  if (known != impl_->lowest.end()) return {0.0f, -known->second, 0.0f};
  Impl& d = *impl_;
  const Tensor rot6d = d.upload(pose_6d);
  Tensor rotations = d.backend->create_tensor(9 * kBodyJoints);
  d.backend->rot6d_to_matrix({kBodyJoints}, {&rot6d, &rotations});
  const BodyShapes shapes = d.rig.shape(d.upload(betas), 1, true);
  const std::vector<FramePiece> pieces = {{0, 0, 1}};
  const BodyFrames frames =
      d.rig.pose(shapes, pieces, 1, rotations, d.upload(std::vector<float>(3, 0.0f)), {false, true});
  std::vector<float> vertices(frames.mesh.size());
  d.backend->read(frames.mesh, vertices);
  float lowest = vertices.at(1);
  for (size_t v = 1; v < vertices.size(); v += 3) {
    if (!std::isfinite(vertices[v])) throw Error("the posed body is not finite (a degenerate 6D rotation?)");
    lowest = std::min(lowest, vertices[v]);
  }
  // Whole-cache reset: the common files repeat a few shapes, and a file of distinct shapes
  // gains nothing from any eviction order.
  if (d.lowest.size() >= kCached) d.lowest.clear();
  d.lowest.emplace(std::move(key), lowest);
  return {0.0f, -lowest, 0.0f};
}

}  // namespace toho
