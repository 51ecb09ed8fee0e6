#pragma once
// A request of `toho generate` as the user gave it: the flags' values, then a requests line's
// keys over them (cli/request_fields.hpp is the table of both). Compact on purpose: a run holds
// one per line until it ends, and builds the full GenerateRequest only when the request's
// window of the run comes up (cli/request_set.hpp).
#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "toho/toho.hpp"

namespace toho::cli {

struct RequestSpec {
  std::string task;            // empty: the model's first task
  std::string object = "mug";  // a built-in name or a mesh path
  float object_scale = 1.0f;   // ObjectLoadOptions::scale: multiplies every coordinate of the object
  // The mug's centre on a table 0.87 m high (as the training data's tables), 1.6 m ahead of the start (+z), 0.15 m to
  // the body's right (-x), just off the straight path.
  std::array<float, 3> object_translation{-0.15f, 0.92f, 1.60f};
  AxisAngle object_axis_angle{};
  bool support = true;  // --support auto: a box under an object that starts above the floor
  std::array<float, kBodyShapes> betas{};
  // A preset name or the file the pose came from; the pose itself (55 x 6, 6D rows), shared by
  // every request that names the same source.
  std::string start_pose_source = "stand";
  std::string start_up = "auto";  // a .npz start pose's up axis: auto, y or z (cli/start_pose_file.hpp)
  std::shared_ptr<const std::vector<float>> start_pose;
  // SMPL-X transl; none: x = z = 0 and y standing the posed body on the ground (its lowest
  // vertex at y = 0, for the request's body, betas and start pose; GroundContact).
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
inline constexpr uint32_t kMaxVariations = 10000;
inline constexpr double kMaxFps = 10000.0;

// A segment's τ and duration from its settings at `fps`, and the τ spec that says both (the
// echo: a spec given, "uniform:N", or "duration:S@F"). Errors name `what`.
struct ResolvedSegment {
  std::vector<float> tau;
  double seconds = 0;
  std::string spec;
};
ResolvedSegment resolve_segment(const RequestSpec::Segment& segment, double fps, const std::string& what);

// "object_scale": positive and finite once stored as a float.
bool is_object_scale(double scale);
// "object_rotation"'s axis-angle: throws UsageError (`where` first) past kMaxRotationAngle
// radians, where float32 has no digits left for the angle's fraction of a turn.
inline constexpr float kMaxRotationAngle = 1000.0f;
void check_rotation_angle(const std::array<float, 3>& axis_angle, const std::string& where);

}  // namespace toho::cli
