// The AMASS-style .npz export (write_amass_npz, docs/EXPORTS.md): the keys AMASS's SMPL-X
// files and the Blender SMPL-X add-on read, in toho's y-up frame and float32, then the up axis,
// the object's motion and the frame timing. write_amass_exact_npz writes AMASS's conventions.
#include <algorithm>
#include <string>
#include <vector>

#include "runtime/export/export_input.hpp"
#include "toho/error.hpp"
#include "toho/motion_export.hpp"
#include "toho/motion_source.hpp"
#include "toho/npz.hpp"
#include "toho/rotation.hpp"

namespace toho {
namespace {

// SMPL-X's pose vector in joint order: root (1), body (21), jaw (1), eyes (2), hands (2 x 15).
constexpr uint32_t kBodyPoseJoints = 21, kEyeJoints = 2, kHandJoints = 30;

// Columns [first, first + count) of each row of a rows x width array.
std::vector<float> columns(const std::vector<float>& values, uint64_t rows, uint64_t width, uint64_t first,
                           uint64_t count) {
  std::vector<float> out;
  out.reserve(rows * count);
  for (uint64_t r = 0; r < rows; ++r) {
    const auto begin = values.begin() + static_cast<std::ptrdiff_t>(r * width + first);
    out.insert(out.end(), begin, begin + static_cast<std::ptrdiff_t>(count));
  }
  return out;
}

// The source_* keys: the request's inputs to stages 3 and 4 and the keyframes stages 1 and 2
// made, with the model and body that ran (read back by read_motion_source).
void add_source(NpzWriter& npz, const std::filesystem::path& path, const MotionExportInput& input) {
  const GenerateRequest& q = *input.source.request;
  const GeneratedMotion& m = *input.motion;
  if (m.keyframes.sampler_output.empty() || m.keyframes.goal_output.size() % 2 != 0 ||
      m.keyframes.goal_output.empty()) {
    throw Error(path.string() + ": a source needs the motion's keyframes (GeneratedMotion::keyframes is empty)");
  }
  if (input.model.fingerprint.empty()) {
    throw Error(path.string() + ": a source needs the model's fingerprint (MotionModelInfo::fingerprint is empty)");
  }
  std::vector<float> start_pose = q.start_pose;
  if (start_pose.empty()) {
    for (uint32_t j = 0; j < kBodyJoints; ++j) start_pose.insert(start_pose.end(), {1, 0, 0, 0, 1, 0});
  }
  if (start_pose.size() != 6ull * kBodyJoints) {
    throw Error(path.string() + ": the source request's start_pose has " + std::to_string(start_pose.size()) +
                " values, expected " + std::to_string(6 * kBodyJoints));
  }
  npz.add("source_version", std::vector<uint64_t>{}, std::vector<int32_t>{kMotionSourceVersion});
  npz.add_string("source_model", input.model.name);
  npz.add_string("source_model_fingerprint", input.model.fingerprint);
  npz.add_string("source_body", input.body->name);
  npz.add_string("source_task", q.task);
  npz.add("source_start_pose", std::vector<uint64_t>{kBodyJoints, 6}, start_pose);
  npz.add("source_start_translation", std::vector<uint64_t>{3}, q.start_translation);
  npz.add("source_object_rotation", std::vector<uint64_t>{3, 3}, q.object_rotation);
  npz.add("source_object_translation", std::vector<uint64_t>{3}, q.object_translation);
  npz.add("source_durations", std::vector<uint64_t>{2},
          std::vector<double>{q.approach.duration_seconds, q.manipulation.duration_seconds});
  npz.add("source_sampler_output", std::vector<uint64_t>{m.keyframes.sampler_output.size()},
          m.keyframes.sampler_output);
  npz.add("source_goal_output", std::vector<uint64_t>{2, m.keyframes.goal_output.size() / 2}, m.keyframes.goal_output);
  if (!input.source.request_json.empty()) npz.add_string("source_request", input.source.request_json);
  npz.add("source_refined", std::vector<uint64_t>{}, std::vector<int32_t>{m.refinement ? 1 : 0});
}

}  // namespace

void write_amass_npz(const std::filesystem::path& path, const MotionExportInput& input, double frame_rate) {
  exports::check_export_input(path, input);
  exports::check_frame_rate(path, frame_rate);
  const GeneratedMotion& m = *input.motion;
  const uint64_t n = m.frames;
  constexpr uint64_t pose_width = 3ull * kBodyJoints;

  // Stored (not deflated), as np.savez: the file is small and opens without inflating.
  NpzWriter npz(path, NpzCompression::stored);
  npz.add("poses", std::vector<uint64_t>{n, pose_width}, m.axis_angle);
  npz.add("trans", std::vector<uint64_t>{n, 3}, m.translation);
  npz.add("betas", std::vector<uint64_t>{kBodyShapes}, input.betas);
  npz.add("num_betas", std::vector<uint64_t>{}, std::vector<int64_t>{kBodyShapes});
  npz.add_string("gender", input.body->gender);
  npz.add_string("surface_model_type", "smplx");
  npz.add("mocap_frame_rate", std::vector<uint64_t>{}, std::vector<double>{frame_rate});
  npz.add("mocap_time_length", std::vector<uint64_t>{}, std::vector<double>{double{m.time.back()} - m.time.front()});
  // AMASS's SMPL-X files also split the pose by part.
  uint64_t at = 0;
  auto part = [&](const char* key, uint64_t joints) {
    npz.add(key, std::vector<uint64_t>{n, 3 * joints}, columns(m.axis_angle, n, pose_width, at, 3 * joints));
    at += 3 * joints;
  };
  part("root_orient", 1);
  part("pose_body", kBodyPoseJoints);
  part("pose_jaw", 1);
  part("pose_eye", kEyeJoints);
  part("pose_hand", kHandJoints);

  // TOHO's own keys: the up axis, the object, the frame timing, the world joints and the foot
  // contacts. AMASS's files are z up and say nothing; this one is y up and says so.
  npz.add_string("up_axis", "y");
  std::vector<float> object_orient;
  object_orient.reserve(n * 3);
  for (uint64_t f = 0; f < n; ++f) {
    Matrix3 r;
    std::copy_n(m.object_rotation.begin() + static_cast<std::ptrdiff_t>(9 * f), 9, r.begin());
    const AxisAngle a = axis_angle_from_rotation(r);
    object_orient.insert(object_orient.end(), a.begin(), a.end());
  }
  npz.add("object_transl", std::vector<uint64_t>{n, 3}, m.object_translation);
  npz.add("object_orient", std::vector<uint64_t>{n, 3}, object_orient);
  npz.add("time", std::vector<uint64_t>{n}, m.time);
  npz.add("tau", std::vector<uint64_t>{n}, m.tau);
  npz.add("segment", std::vector<uint64_t>{n}, std::vector<int32_t>(m.segment.begin(), m.segment.end()));
  npz.add("joints", std::vector<uint64_t>{n, kBodyJoints, 3}, m.joints);
  if (!m.contacts.empty()) npz.add("contacts", std::vector<uint64_t>{n, m.contacts.size() / n}, m.contacts);
  if (input.object != nullptr) npz.add_string("object_name", input.object->name);
  if (input.source.request != nullptr) add_source(npz, path, input);
  npz.commit();
}

}  // namespace toho
