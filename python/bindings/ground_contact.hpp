#pragma once
// Where a request's body stands when no start translation is given: x = z = 0 and y putting the
// lowest vertex of the posed mesh on the floor, as `toho generate` places it (the procedural
// training data's convention; cli/generate_request.hpp has the CLI's own, cached per run). The
// mesh is skinned by BodyRig on a cpu backend of its own.
#include <array>
#include <map>
#include <memory>
#include <vector>

#include "toho/backend.hpp"
#include "toho/body.hpp"
#include "toho/body_rig.hpp"

namespace toho::python {

class GroundContact {
 public:
  explicit GroundContact(const BodyModel& body);
  // pose_6d: 55 x 6. Results are cached per (betas, pose). One caller at a time.
  std::array<float, 3> translation(const std::array<float, kBodyShapes>& betas, const std::vector<float>& pose_6d);

 private:
  std::unique_ptr<Backend> backend_;
  BodyRig rig_;
  std::map<std::vector<float>, float> lowest_;  // (betas, pose) -> the lowest vertex's y at transl 0
};

}  // namespace toho::python
