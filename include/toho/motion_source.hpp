#pragma once
// A toho .npz motion read back as what made it (the source_* keys of write_amass_npz,
// docs/EXPORTS.md "Source"): the request's inputs to stages 3 and 4 and the keyframes of
// stages 1 and 2, so the same motion can be made again at any other τ (toho upsample).
#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "toho/generator.hpp"

namespace toho {

// The version of the source_* keys this library writes and reads.
inline constexpr int32_t kMotionSourceVersion = 1;

struct MotionSourceFile {
  // Task, betas, start pose and translation, the object's initial pose, segment durations and
  // keyframes; no object (request.object is null) and no τ (request.*.tau empty).
  GenerateRequest request;
  std::string model_name, model_fingerprint;  // the model that made it (model_fingerprint())
  std::string body_name;                      // "procedural" or the SMPL-X file
  std::string request_json;                   // the request as toho generate understood it; may be empty
  double frame_rate = 0;                      // mocap_frame_rate
  // Each segment's τ as in the file, in order; the manipulation's starts at 0 (the touch frame
  // the approach shares is put back).
  std::array<std::vector<float>, 2> tau;
  uint32_t frames = 0;
  bool refined = false;  // stage 5 ran (source_refined; files without the key were made before it existed)
};

// Reads and checks every key stages 3 and 4 need (shape, finite values, version); one
// toho::Error naming the file and the key, and saying how the file can be made, otherwise.
MotionSourceFile read_motion_source(const std::filesystem::path& path);

// A segment's τ at `fps`: when `tau` is uniform (i / n) and fps is k times `frame_rate` for a
// whole k, the uniform k n intervals, so every τ of the input is among the output's, bit for
// bit; otherwise round(duration * fps) + 1 uniform frames (tau_from_duration).
std::vector<float> resampled_tau(std::span<const float> tau, double frame_rate, double duration_seconds, double fps);

}  // namespace toho
