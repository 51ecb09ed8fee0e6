#pragma once
// A body model made resident on one backend, and the body's whole forward pass on it:
// the shape blend once per sequence (on the linear op), then per frame forward kinematics,
// pose correctives (linear op, when the model has them) and linear blend skinning of the
// markers and, when asked, the full mesh. Everything is recorded on the backend; nothing is
// read back, so a caller can chain it with the other stages and submit once.
#include <cstdint>
#include <span>

#include "toho/backend.hpp"
#include "toho/body.hpp"

namespace toho {

// The shape blend of `sequences` bodies.
struct BodyShapes {
  uint32_t sequences = 0;
  Tensor rest_joints;  // sequences x 55 x 3
  Tensor markers;      // sequences x markers x 3, rest pose
  Tensor mesh;         // sequences x vertices x 3, rest pose; only when shaped with the mesh
};

struct BodyPoseOptions {
  bool markers = true;
  bool mesh = false;  // needs shapes made with the mesh
};

// Per frame outputs, rows of the frame buffers as the pieces address them.
struct BodyFrames {
  uint32_t rows = 0;
  Tensor joints;      // rows x 55 x 3, world positions
  Tensor transforms;  // rows x 55 x 12, the skinning transforms (rest -> posed, with t)
  Tensor markers;     // rows x markers x 3, when asked
  Tensor mesh;        // rows x vertices x 3, when asked
};

class BodyRig {
 public:
  // Uploads the model's tensors; the backend and the body must outlive the rig.
  BodyRig(Backend& backend, const BodyModel& body);

  const BodyModel& body() const { return body_; }
  uint32_t marker_count() const { return markers_.vertices; }
  // The most influences (non-zero skin weights) of any vertex of the mesh.
  uint32_t mesh_influences() const { return mesh_.influences; }

  // betas: sequences x kBodyShapes.
  BodyShapes shape(const Tensor& betas, uint32_t sequences, bool with_mesh) const;
  // rotations: rows x 55 x 9 local rotations (row-major), translations: rows x 3.
  BodyFrames pose(const BodyShapes& shapes, std::span<const FramePiece> pieces, uint32_t rows, const Tensor& rotations,
                  const Tensor& translations, const BodyPoseOptions& options = {}) const;

 private:
  // The model restricted to some vertices (the markers, or all of them).
  struct Subset {
    uint32_t vertices = 0;
    uint32_t influences = 0;
    Tensor v_template;         // vertices x 3
    Tensor shapedirs;          // (vertices x 3) x kBodyShapes
    Tensor posedirs;           // (vertices x 3) x 486; invalid when the model has none
    Tensor influence_joints;   // vertices x influences, uint32 words
    Tensor influence_weights;  // vertices x influences
  };
  Subset make_subset(std::span<const uint32_t> vertices) const;
  Tensor blend_shapes(const Subset& subset, const Tensor& betas, uint32_t sequences) const;
  Tensor skin(const Subset& subset, const Tensor& shaped, const BodyShapes& shapes, std::span<const FramePiece> pieces,
              uint32_t rows, const Tensor& transforms, const Tensor* pose_features) const;

  Backend& backend_;
  const BodyModel& body_;
  Tensor joint_template_;   // 55 x 3
  Tensor joint_shapedirs_;  // (55 x 3) x kBodyShapes
  Subset markers_;
  Subset mesh_;
};

}  // namespace toho
