#pragma once
// The procedural body's control cage: a coarse closed polygon mesh box-modelled around the
// skeleton (torso rings; neck and head, arms, legs, feet, palms, fingers and thumbs extruded
// from faces of it), with skin weights on every cage vertex. Its topology never depends on the
// knobs, only its positions do, so differences of two cages are shape displacements.
#include "runtime/body/procedural/body_params.hpp"
#include "runtime/body/procedural/body_skeleton.hpp"
#include "runtime/body/procedural/polygon_mesh.hpp"

namespace toho::body::procedural {

struct BodyCage {
  PolygonMesh mesh;   // compacted, closed, counter-clockwise seen from outside
  Skeleton skeleton;  // with the stature scale applied, like the mesh
};

BodyCage build_body_cage(const BodyParams& params);

}  // namespace toho::body::procedural
