#pragma once
// A body model in the SMPL-X form: template mesh, linear shape directions, pose correctives,
// skin weights and a 55-joint tree. Two sources fill it: the public SMPL-X release files
// (load_smplx) and the procedural default body that ships inside the library
// (procedural_body). Everything downstream (skinning, stage 4, exports) sees only this.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace toho {

inline constexpr uint32_t kBodyJoints = 55;
inline constexpr uint32_t kBodyShapes = 10;                       // β used by the engine
inline constexpr uint32_t kPoseFeatures = 9 * (kBodyJoints - 1);  // 486: (R_j - I), j >= 1

// Named surface points. Stage 4 needs the right palm and the five right fingertips (thumb,
// index, middle, ring, pinky, docs/MODEL.md, "Stage 4"); the contact head needs the eight foot
// markers in docs/MODEL.md, "Stage 3" order. Extras are carried through for the user.
struct BodyMarker {
  std::string name;
  uint32_t vertex = 0;
};
struct MarkerTable {
  uint32_t right_palm = 0;
  std::array<uint32_t, 5> right_fingertips{};  // thumb, index, middle, ring, pinky
  // L heel, R heel, L big toe, R big toe, L small toe, R small toe, L ball, R ball.
  std::array<uint32_t, 8> foot_contacts{};
  std::vector<BodyMarker> extras;

  // The 6 hand markers then the 8 foot markers then the extras, as one vertex list.
  std::vector<uint32_t> vertices() const;
  std::vector<std::string> names() const;
};
// Names of the fixed markers in vertices() order (the first 14 entries of names()).
extern const std::array<const char*, 14> kFixedMarkerNames;

struct BodyModel {
  std::string name;    // "procedural" or the file it came from
  std::string gender;  // "neutral", "male", "female"
  uint32_t vertex_count = 0;
  uint32_t shape_count = 0;  // columns of shapedirs (kBodyShapes for every model the engine builds)

  std::vector<float> v_template;       // vertex_count x 3
  std::vector<uint32_t> faces;         // triangles x 3, counter-clockwise seen from outside
  std::vector<float> shapedirs;        // vertex_count x 3 x shape_count (SMPL-X layout)
  std::vector<float> posedirs;         // vertex_count x 3 x kPoseFeatures; empty = no correctives
  std::vector<float> skin_weights;     // vertex_count x kBodyJoints, rows sum to 1
  std::vector<float> joint_template;   // kBodyJoints x 3: J_regressor · v_template
  std::vector<float> joint_shapedirs;  // kBodyJoints x 3 x shape_count: J_regressor · shapedirs
  std::vector<int32_t> parents;        // kBodyJoints, parents[0] = -1, parents[j] < j
  MarkerTable markers;

  uint32_t triangle_count() const { return static_cast<uint32_t>(faces.size() / 3); }
};

// The SMPL-X joint names in joint order (docs/MODEL.md, "Conventions").
extern const std::array<const char*, kBodyJoints> kSmplxJointNames;
// The SMPL-X parent list (docs/MODEL.md, "Conventions").
extern const std::array<int32_t, kBodyJoints> kSmplxParents;

// Checks every size and invariant (finite values, indices in range, parents ordered, weights
// summing to 1, markers on the mesh); throws toho::Error naming the first field that is wrong.
void validate_body_model(const BodyModel& body);

// The procedural default body: built in code on first use, the same for every call.
const BodyModel& procedural_body();

struct SmplxLoadOptions {
  // Replaces the default marker table (docs/BODY.md); see load_marker_table.
  std::optional<std::filesystem::path> marker_file;
};
// Reads SMPLX_NEUTRAL/MALE/FEMALE.npz as released (v1.0 with 20 shape directions, v1.1 with
// 400): the first kBodyShapes shape directions are kept, J_regressor is folded into
// joint_template and joint_shapedirs. Errors name the key and the file.
BodyModel load_smplx(const std::filesystem::path& npz, const SmplxLoadOptions& options = {});

// The SMPL-X marker table: fingertips, heels and toes are the smplx package's vertex ids
// (docs/MODEL.md, "Stage 4"); the palm and the balls of the feet, which have none, are found on
// `body`'s rest mesh by the rules in docs/BODY.md.
MarkerTable default_smplx_markers(const BodyModel& body);

// A JSON marker file: {"right_palm": 1234, "right_fingertips": [..5..], "foot_contacts":
// [..8..], "extras": {"name": vertex, ...}}; every key optional, absent ones keep `base`.
// Vertices are checked against `vertex_count`; errors name the file and the key.
MarkerTable load_marker_table(const std::filesystem::path& json, const MarkerTable& base, uint32_t vertex_count);

}  // namespace toho
