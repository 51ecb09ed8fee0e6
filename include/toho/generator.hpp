#pragma once
// The whole TOHO request (docs/MODEL.md, "The whole request") on one backend: from a task, an object at its
// initial pose and a human's shape and start pose to a complete human-object motion.
//
//   stage 1  object sampler (cVAE decoder): where the task takes the object
//   stage 2  goal net (cVAE decoder) twice: the touch keyframe (object at its start) and the
//            task keyframe (object at its sampled end), BPS features computed on the device
//   stage 3  the inbetweener: approach (start -> touch) and manipulation (touch -> task)
//   stage 4  the body's markers (FK + LBS), the object carried by the right hand (Kabsch)
//
// A batch is cut into chunks; each chunk's four stages are recorded on the device and submitted
// once, with a single read of the results at the end (no host round trip between stages).
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "toho/backend.hpp"
#include "toho/body.hpp"
#include "toho/model.hpp"
#include "toho/object.hpp"
#include "toho/refine_ops.hpp"
#include "toho/rotation.hpp"

namespace toho {

// The frames of one segment: τ values in [0, 1] (any schedule of tau_schedule.hpp) and how
// long the segment lasts, which gives each frame its time.
struct SegmentTiming {
  std::vector<float> tau;
  double duration_seconds = 63.0 / 30.0;
};

// The outputs of stages 1 and 2 for one request, in its canonical frame: with the request's
// start and the object's initial pose they fix stages 3 and 4, so a motion can be made again at
// any other τ (toho upsample) without the object's points or the latents.
struct MotionKeyframes {
  std::vector<float> sampler_output;  // stage 1's row: t_off (3), r_off (6D)
  std::vector<float> goal_output;     // stage 2's two rows, touch then task: pose (6D) and transl, each
  bool empty() const { return sampler_output.empty() && goal_output.empty(); }
};

struct GenerateRequest {
  std::string task;                                    // one of the model's tasks
  std::shared_ptr<const ObjectShape> object;           // its points feed the BPS feature
  Matrix3 object_rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};  // initial pose, world
  std::array<float, 3> object_translation{};
  std::array<float, kBodyShapes> betas{};
  std::vector<float> start_pose;             // 55 x 6 (6D, docs/MODEL.md rows); empty: the rest pose
  std::array<float, 3> start_translation{};  // SMPL-X transl, world
  uint64_t seed = 0;
  // Which latent stream of `seed` the request draws from (Philox key (seed), counter (stream,
  // stage)); negative: its position in the batch. Give it to get the same motion one by one.
  int64_t stream = -1;
  SegmentTiming approach, manipulation;  // empty tau: 64 uniform frames each
  // Given (GeneratedMotion::keyframes of an earlier run with the same model, body and request):
  // stages 1 and 2 are skipped, the object may be null, and the frames at τ the earlier run had
  // come back bit for bit.
  std::optional<MotionKeyframes> keyframes;
};

struct GeneratedMotion;

// The limits of a request's values. Past them the motion is not finite, or not meaningful in
// float32: a request outside them fails alone, before any stage runs, with the field named
// (GeneratedMotion::error); the others run. docs/RELIABILITY.md.
inline constexpr float kMaxBetaMagnitude = 10.0f;       // |β_k|: SMPL-X shapes lie within a few units
inline constexpr float kMaxPositionMeters = 1000.0f;    // each coordinate of start_translation, object_translation
inline constexpr float kMaxObjectReachMeters = 100.0f;  // an object's farthest point from its origin
inline constexpr double kMaxSegmentSeconds = 86400.0;   // a segment's duration_seconds
inline constexpr float kMaxTemperature = 100.0f;        // GenerateOptions::temperature, in [0, this]
inline constexpr float kRotationTolerance = 1e-3f;      // object_rotation: |R·Rᵀ - I| and |det R - 1|

// The frames of one chunk when GenerateOptions::on_motion streams: about 10 KB each are in
// flight (device and host), so this bounds a streaming run's memory whatever its requests.
inline constexpr uint64_t kStreamChunkFrames = 16384;

struct GenerateOptions {
  float temperature = 1.0f;         // scales every latent z
  uint32_t max_chunk_requests = 0;  // 0: as many as fit the backend's limits
  // Time each stage (GenerateStats): every stage then ends with a finish(), so a chunk takes
  // one submit per stage instead of one. For benchmarks.
  bool profile_stages = false;
  // Stage 5 (docs/REFINEMENT.md): feet pinned and above the floor, the hand onto the object and
  // the object rigid in it, carried to stage 1's target. Off: the networks' motion as it is.
  bool refine = true;
  RefineSettings refine_settings;
  // Called after each chunk with the requests done, of how many, and the frames made so far.
  std::function<void(size_t done, size_t total, uint64_t frames)> on_chunk_done;
  // Streaming: called once per request with its motion moved out, as soon as its chunk is read
  // back (requests that failed their checks first); generate() then returns empty motions, and
  // memory stays bounded by a chunk whatever the number of requests. The next chunk is already
  // running on the device meanwhile, so the callback's work (writing files) overlaps it.
  // Streaming chunks hold at most kStreamChunkFrames frames (at least one request).
  std::function<void(size_t index, GeneratedMotion&& motion)> on_motion;
};

// One request's motion, per frame, in the world frame. The touch frame, shared by the two
// segments, appears once (when the approach ends at τ = 1 and the manipulation starts at 0).
// What stage 5 changed in one request, before -> after (index 0 -> 1), canonical and world
// alike (heights and horizontal distances).
struct RefinementFigures {
  uint32_t planted_intervals[2] = {0, 0};  // left, right foot
  float foot_slide_cm[2] = {0, 0};         // mean horizontal slide of a planted foot from where it was planted
  float lowest_foot_cm[2] = {0, 0};        // the lowest foot marker over the whole motion (floor at 0)
  float palm_gap_cm[2] = {0, 0};           // palm marker to the nearest object point at the touch frame
  float object_error_cm[2] = {0, 0};       // the object's final position against stage 1's target
  float object_error_degrees[2] = {0, 0};
};

struct GeneratedMotion {
  std::string error;                  // non-empty: the request was not run, this says why (the others were)
  std::vector<std::string> warnings;  // e.g. the object is larger than the BPS ball
  uint32_t frames = 0;
  std::vector<float> time;                      // seconds from the start
  std::vector<float> tau;                       // within the frame's segment
  std::vector<uint8_t> segment;                 // 0 approach, 1 manipulation
  std::vector<float> pose_6d;                   // frames x 55 x 6
  std::vector<float> rotations;                 // frames x 55 x 9, row-major, local (parent-relative)
  std::vector<float> axis_angle;                // frames x 55 x 3
  std::vector<float> translation;               // frames x 3, SMPL-X transl
  std::vector<float> joints;                    // frames x 55 x 3, world positions
  std::vector<float> object_rotation;           // frames x 9
  std::vector<float> object_translation;        // frames x 3
  std::vector<float> contacts;                  // frames x 8 foot-contact probabilities, when the model has them
  MotionKeyframes keyframes;                    // stages 1 and 2's outputs, to run stages 3 and 4 again
  std::optional<RefinementFigures> refinement;  // when stage 5 ran
  // The sampled final object pose (stage 1), world.
  Matrix3 final_object_rotation{};
  std::array<float, 3> final_object_translation{};
};

struct GenerateStats {
  uint32_t chunks = 0;
  double seconds = 0;
  // With profile_stages: stage 1 (object sampler), 2 (BPS, goal net), 3 (keyframes, synthesis,
  // INR), 4 (markers, object motion), 5 (refinement), then the read back and the host's output
  // assembly.
  double stage_seconds[5] = {0, 0, 0, 0, 0};
  double output_seconds = 0;
};

class Generator {
 public:
  // Uploads every network and the body; the backend, the model and the body must outlive it.
  Generator(Backend& backend, const Model& model, const BodyModel& body);
  ~Generator();

  // Bad requests (unknown task, non-finite values, no object, τ out of range) get an error
  // naming the request index and field; the others still run.
  std::vector<GeneratedMotion> generate(std::span<const GenerateRequest> requests, const GenerateOptions& options = {},
                                        GenerateStats* stats = nullptr) const;

  // Requests per chunk on this backend at the given frames per request.
  uint32_t chunk_capacity(uint64_t frames_per_request) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace toho
