#pragma once
// Motion exports people can open (docs/EXPORTS.md):
//   write_glb          glTF 2.0 binary: the shaped, skinned body, its 55-joint skeleton, the object,
//                      its support and one animation (Blender, three.js, any glTF viewer)
//   write_amass_npz    AMASS-style .npz: SMPL-X axis-angle poses, transl, betas (numpy, the
//                      Blender SMPL-X add-on), plus the object's motion and the frame times;
//                      y up, as the generator (its key up_axis says so)
//   write_amass_exact_npz  what AMASS's SMPL-X files hold and nothing else: z up, float64,
//                      16 betas, transl for the body's own pelvis (smplx, human_body_prior)
//   write_motion_json  every per-frame output as JSON arrays, with the request
// Frames are in the world frame, y up, metres, as Generator returns them (but the AMASS-exact
// file's, turned by kYUpToZUp). Every write is atomic
// (a temporary file beside the path, then a rename); errors are toho::Error naming the file.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "toho/body.hpp"
#include "toho/generator.hpp"
#include "toho/object.hpp"
#include "toho/rotation.hpp"
#include "toho/scene_support.hpp"

namespace toho {

// The turn from toho's y-up world to AMASS's z-up one, row-major: +90° about x, so +y goes to
// +z and +z (the default start's facing) to -y, as Blender's glTF importer turns a .glb.
inline constexpr Matrix3 kYUpToZUp = {1, 0, 0, 0, 0, -1, 0, 1, 0};

// Which model made a motion: the JSON export's "model" (null when the name is empty).
struct MotionModelInfo {
  std::string name;         // the file it was loaded from, or the embedded default model's file name
  bool embedded = false;    // the library's embedded default model (include/toho/default_model.hpp)
  std::string provenance;   // the manifest's
  std::string fingerprint;  // model_fingerprint(): the npz's source_model_fingerprint
};

// What `toho upsample` needs to make the motion again at other τ: the npz's source_* keys
// (docs/EXPORTS.md, "Source"). Without a request the npz has none.
struct MotionSource {
  const GenerateRequest* request = nullptr;  // the request that made the motion
  std::string request_json;                  // the request as understood (toho generate's), or empty
};

struct MotionExportInput {
  const GeneratedMotion* motion = nullptr;  // frames >= 1, no error, every array sized for its frames
  const BodyModel* body = nullptr;          // the body the motion was generated with
  std::array<float, kBodyShapes> betas{};   // the request's shape
  const ObjectShape* object = nullptr;      // null: no object in the glTF (the npz and JSON keep its pose)
  std::string name;                         // names the glTF scene and animation, e.g. "request_0"
  MotionModelInfo model;                    // the JSON export's "model"
  // A static box under the object's start (support_under, scene_support.hpp): the glTF's
  // "support" node and the JSON's "support"; none: neither (the npz never has one).
  std::optional<SupportBox> support;
  MotionSource source;  // the npz's source_* keys; needs motion->keyframes and model.fingerprint
};

void write_glb(const std::filesystem::path& path, const MotionExportInput& input);

// frame_rate (> 0, finite): the rate the frames were scheduled at, stored as mocap_frame_rate;
// the per-frame `time` array is authoritative where the τ schedule was not uniform in time.
void write_amass_npz(const std::filesystem::path& path, const MotionExportInput& input, double frame_rate);

// The same motion as AMASS's SMPL-X files are (docs/EXPORTS.md, "AMASS-exact .npz"): the world
// turned by kYUpToZUp, float64, betas padded to 16, and trans = C·(J_0 + transl) - J_0 with J_0
// the body's shaped rest pelvis, so SMPL-X's forward pass with the body's model file and these
// arrays puts every joint where the generator did (turned). No object, times or toho keys.
void write_amass_exact_npz(const std::filesystem::path& path, const MotionExportInput& input, double frame_rate);

// request_json: the request as understood, embedded verbatim as "request" (it must be valid
// JSON; empty writes null). frame_rate as for write_amass_npz.
void write_motion_json(const std::filesystem::path& path, const MotionExportInput& input, double frame_rate,
                       std::string_view request_json = {});

// The keyframe times the glTF animation uses: `time` with every value that does not exceed the
// one before it raised to the next float after it (glTF needs strictly increasing times; the
// generator repeats a time only at a segment boundary whose τ schedules both hold the touch
// frame). Throws toho::Error when a time is not finite, the first is negative, or a time goes
// back by more than a repeat.
std::vector<float> strictly_increasing_times(std::span<const float> time);

}  // namespace toho
