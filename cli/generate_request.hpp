#pragma once
// What `toho generate` runs: the requests as understood from the flags and a --requests
// JSONL file, each with the settings its outputs need (name, frame rate) and a JSON echo.
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "toho/toho.hpp"

namespace toho::cli {

// Every key a requests line may hold (and the .json export's "request" echoes), for the
// help and the unknown-key message.
inline constexpr const char* kRequestKeys =
    "id, task, object, object_scale, object_translation, object_rotation, support, betas, start_pose, "
    "start_translation, seed, variations, variation, fps, frames, duration, approach_tau, manipulation_tau, "
    "approach_duration, manipulation_duration";

struct CliRequest {
  GenerateRequest request;
  uint64_t id = 0;  // RequestDefaults::id, resolved
  uint32_t variation = 0;
  std::string name;                   // output file stem
  double fps = 30.0;                  // the npz's mocap_frame_rate
  std::string understood;             // the request as understood, as JSON
  std::string where;                  // the input it came from: "FILE:LINE" or "the command line"
  std::optional<SupportBox> support;  // the exported scene's box under the object (--support auto)
};

// A start pose preset ("stand", "rest"; include/toho/body_pose.hpp) as 55 x 6 (6D rows).
// Throws UsageError naming the presets for another name.
std::vector<float> start_pose_preset(const std::string& name);

// The defaults every request starts from (the flags), then overridden per JSONL line. They
// match the procedural training data (docs/TRAINING.md): the human stands at the origin,
// arms down, facing +z, feet on the ground (y = 0); the object is on a table ahead.
struct RequestDefaults {
  std::string task;            // empty: the model's first task
  std::string object = "mug";  // a built-in name or a mesh path
  float object_scale = 1.0f;   // ObjectLoadOptions::scale: multiplies every coordinate of the object
  // The mug's centre on a table 0.87 m high (as the training data's tables), 1.6 m ahead of the start (+z), 0.15 m to
  // the body's right (-x), just off the straight path.
  std::array<float, 3> object_translation{-0.15f, 0.92f, 1.60f};
  AxisAngle object_axis_angle{};
  bool support = true;  // --support auto: a box under an object that starts above the floor
  std::array<float, kBodyShapes> betas{};
  std::string start_pose_source = "stand";                     // a preset name or the file the pose came from
  std::vector<float> start_pose = start_pose_preset("stand");  // 55 x 6
  // A .npz start pose's up axis (--start-up auto|y|z; cli/start_pose_file.hpp) and the body
  // whose pelvis a z-up file's transl turns about (null: the procedural body).
  std::string start_up = "auto";
  const BodyModel* start_body = nullptr;
  // SMPL-X transl; none: x = z = 0 and y standing the posed body on the ground (its lowest
  // vertex at y = 0, for the request's body, betas and start pose; ground_translation).
  std::optional<std::array<float, 3>> start_translation;
  uint64_t seed = 0;
  // The request's identity (docs/BATCH.md): latents are keyed by (seed, id, variation), never by
  // the position in a batch. id: the "id" key, else the 0-based line number in the requests
  // file (0 from the flags alone).
  std::optional<uint64_t> id;
  uint32_t variations = 1;
  std::optional<uint32_t> variation;  // "variation": only this one of the request's variations
  // Each segment's schedule as given, the same from flags and keys (resolve_segment): a τ spec
  // wins; else frames and/or a duration at fps; else 3.15 s (the training segments) at fps.
  struct Segment {
    std::optional<std::string> tau;
    std::optional<uint32_t> frames;
    std::optional<double> duration;
  };
  Segment approach, manipulation;
  double fps = 30.0;
};

// The latent stream of a request's variation: the id in the low 32 bits of Philox's stream, the
// variation in the high ones (ids below 2^32).
inline int64_t latent_stream(uint64_t id, uint32_t variation) {
  return static_cast<int64_t>(id | (uint64_t{variation} << 32));
}
inline constexpr uint64_t kMaxRequestId = 0xffffffffull;

// A segment's τ and duration from its settings at `fps`, and the τ spec that says both (the
// echo: a spec given, "uniform:N", or "duration:S@F"). Errors name `what`.
struct ResolvedSegment {
  std::vector<float> tau;
  double seconds = 0;
  std::string spec;
};
ResolvedSegment resolve_segment(const RequestDefaults::Segment& segment, double fps, const std::string& what);

// --object and "object": a built-in name (mug, ...) or a mesh / point-cloud file, scaled.
std::shared_ptr<const ObjectShape> load_object_source(const std::string& source, float scale);

// --object-scale and "object_scale": positive and finite once stored as a float.
bool is_object_scale(double scale);
// --object-pose's and "object_rotation"'s axis-angle: throws UsageError (`where` first) past
// kMaxRotationAngle radians, where float32 has no digits left for the angle's fraction of a turn.
inline constexpr float kMaxRotationAngle = 1000.0f;
void check_rotation_angle(const std::array<float, 3>& axis_angle, const std::string& where);
// "x,y,z" and friends; throws UsageError naming the flag.
std::vector<float> parse_floats(const std::string& text, const std::string& flag, size_t min_count, size_t max_count);
// A start pose: a preset (stand, rest), or a file: .npz (AMASS: poses (N,165) axis-angle and
// trans (N,3); frame 0; z up turned to y up, read_start_pose_npz) or .json ({"pose_axis_angle": [165] | "pose_6d":
// [330], "translation": [3]}). Sets the pose (55 x 6) and its source; the translation to the file's, or to none (on the
// ground) for a preset or a file without one. Errors name the presets or the file.
void load_start_pose(const std::string& spec, RequestDefaults& settings);

// The SMPL-X transl that stands `body` with `betas` in `pose_6d` (55 x 6) on the ground: x = z
// = 0, y = -(the lowest vertex of the posed mesh at transl 0), as the procedural training data
// places its bodies. The mesh is skinned by the cpu backend's BodyRig (FK, pose correctives,
// LBS); results are cached per (betas, pose).
class GroundContact {
 public:
  explicit GroundContact(const BodyModel& body);
  ~GroundContact();
  std::array<float, 3> translation(const std::array<float, kBodyShapes>& betas, const std::vector<float>& pose_6d);

 private:
  struct Impl;
  const BodyModel& body_;
  std::unique_ptr<Impl> impl_;  // made on first use
};

// --name: each request's output stem from a template of {id}, {variation}, {task} and {seed}
// (other braces are an error naming the template). The names must be usable file names.
void apply_name_template(const std::string& name_template, std::vector<CliRequest>& requests);
// Two requests with one name would overwrite each other's files: an error naming both ids.
void check_unique_names(const std::vector<CliRequest>& requests);

// The requests of one run: from the defaults alone, or one per line of `jsonl_path` (each
// line's keys override the defaults); every request repeated `variations` times with its own
// latent stream. Objects are loaded once per distinct source; a start translation left to its
// default is put on the ground for `body`. Errors name the line and key. More than
// `max_requests` (lines, or requests once variations are counted) is refused before they are
// built: every request is held in memory until the run ends (a few KB each).
std::vector<CliRequest> build_requests(const RequestDefaults& defaults, const std::string& jsonl_path,
                                       const ModelManifest& manifest, const BodyModel& body, uint64_t max_requests);

// The requests one run takes (times the shard count with --shard K/N: a shard takes its part).
inline constexpr uint64_t kMaxRequestsPerRun = 100000;

}  // namespace toho::cli
