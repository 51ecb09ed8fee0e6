#pragma once
// Where a body stands when a request gives no start translation: x = z = 0 and y putting the
// lowest vertex of the posed mesh on the floor (y = 0), as the procedural training data places
// its bodies and as `toho generate` and the Python bindings do.
#include <array>
#include <memory>
#include <vector>

#include "toho/body.hpp"

namespace toho {

class GroundContact {
 public:
  // `body` must outlive this. The mesh is skinned by BodyRig (FK, pose correctives, LBS) on a
  // cpu backend of its own, made on first use.
  explicit GroundContact(const BodyModel& body);
  ~GroundContact();
  GroundContact(const GroundContact&) = delete;
  GroundContact& operator=(const GroundContact&) = delete;

  // The SMPL-X transl for `betas` in `pose_6d` (55 x 6, 6D rows). The last kCached results are
  // kept, so a file of varied shapes holds bounded memory. One caller at a time. Throws
  // toho::Error for a pose of the wrong size or one that poses the body non-finite.
  std::array<float, 3> translation(const std::array<float, kBodyShapes>& betas, const std::vector<float>& pose_6d);

  static constexpr size_t kCached = 256;

 private:
  struct Impl;
  const BodyModel& body_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace toho
