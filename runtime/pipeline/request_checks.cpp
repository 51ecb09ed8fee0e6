#include "runtime/pipeline/request_checks.hpp"

#include <algorithm>
#include <cmath>
#include <utility>

#include "runtime/math/shortest_number.hpp"
#include "toho/error.hpp"
#include "toho/tau_schedule.hpp"

namespace toho::runtime {
namespace {

std::string field_error(size_t index, const std::string& what) {
  return "request " + std::to_string(index) + ": " + what;
}

// How far R is from a rotation: the largest entry of R·Rᵀ - I, or |det R - 1|.
float rotation_error(const Matrix3& r) {
  float worst = 0;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      const float dot = r[3 * i] * r[3 * j] + r[3 * i + 1] * r[3 * j + 1] + r[3 * i + 2] * r[3 * j + 2];
      worst = std::max(worst, std::fabs(dot - (i == j ? 1.0f : 0.0f)));
    }
  }
  const float det =
      r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
  return std::max(worst, std::fabs(det - 1.0f));
}

}  // namespace

// The checks run in this order: a request with several faults is told the first.
std::string check_request(const GenerateRequest& q, size_t index, const ModelManifest& model,
                          const KeyframeSizes& keyframe_sizes, CheckedRequest& checked) {
  const auto task = std::find(model.tasks.begin(), model.tasks.end(), q.task);
  if (task == model.tasks.end()) {
    std::string known;
    for (const auto& t : model.tasks) known += (known.empty() ? "" : ", ") + t;
    return field_error(index, "task '" + q.task + "' is not one of the model's tasks (" + known + ")");
  }
  checked.task = static_cast<uint32_t>(task - model.tasks.begin());
  if (q.keyframes) {
    const MotionKeyframes& k = *q.keyframes;
    const uint32_t sampler_output = keyframe_sizes.sampler_output, goal_output = keyframe_sizes.goal_output;
    if (k.sampler_output.size() != sampler_output || k.goal_output.size() != 2ull * goal_output) {
      return field_error(index, "keyframes hold " + std::to_string(k.sampler_output.size()) + " + " +
                                    std::to_string(k.goal_output.size()) + " values, this model's are " +
                                    std::to_string(sampler_output) + " + " + std::to_string(2 * goal_output) +
                                    " (another model made them)");
    }
    for (const auto* values : {&k.sampler_output, &k.goal_output}) {
      for (float v : *values) {
        if (!std::isfinite(v)) return field_error(index, "keyframes hold a value that is not finite");
      }
    }
  } else if (!q.object || q.object->points.empty()) {
    return field_error(index, "object is missing (no points)");
  }
  for (size_t k = 0; k < q.betas.size(); ++k) {
    if (!std::isfinite(q.betas[k])) return field_error(index, "betas[" + std::to_string(k) + "] is not finite");
    if (std::fabs(q.betas[k]) > kMaxBetaMagnitude) {
      return field_error(index, "betas[" + std::to_string(k) + "] = " + shortest_text(q.betas[k]) + " is outside [-" +
                                    shortest_text(kMaxBetaMagnitude) + ", " + shortest_text(kMaxBetaMagnitude) + "]");
    }
  }
  if (!q.keyframes && !(q.object->radius <= kMaxObjectReachMeters)) {
    return field_error(index, "object '" + q.object->name + "' reaches " + shortest_text(q.object->radius) +
                                  " m from its origin, over the " + shortest_text(kMaxObjectReachMeters) +
                                  " m limit (is its scale right?)");
  }
  const uint32_t pose = model.pose_size();
  std::vector<float> start_pose = q.start_pose;
  if (start_pose.empty()) {
    for (uint32_t j = 0; j < model.joints; ++j) start_pose.insert(start_pose.end(), {1, 0, 0, 0, 1, 0});
  }
  if (start_pose.size() != pose) {
    return field_error(index, "start_pose has " + std::to_string(start_pose.size()) + " values, expected " +
                                  std::to_string(pose) + " (6D x " + std::to_string(model.joints) + " joints)");
  }
  for (size_t k = 0; k < start_pose.size(); ++k) {
    if (!std::isfinite(start_pose[k])) return field_error(index, "start_pose[" + std::to_string(k) + "] is not finite");
  }
  checked.start_pose = std::move(start_pose);
  for (int k = 0; k < 3; ++k) {
    if (!std::isfinite(q.start_translation[k])) return field_error(index, "start_translation is not finite");
    if (!std::isfinite(q.object_translation[k])) return field_error(index, "object_translation is not finite");
  }
  for (const auto& [field, position] :
       {std::pair{"start_translation", &q.start_translation}, std::pair{"object_translation", &q.object_translation}}) {
    for (int k = 0; k < 3; ++k) {
      if (std::fabs((*position)[k]) > kMaxPositionMeters) {
        return field_error(index, std::string(field) + "[" + std::to_string(k) +
                                      "] = " + shortest_text((*position)[k]) + " m is over " +
                                      shortest_text(kMaxPositionMeters) + " m from the origin");
      }
    }
  }
  for (float v : q.object_rotation) {
    if (!std::isfinite(v)) return field_error(index, "object_rotation is not finite");
  }
  if (const float error = rotation_error(q.object_rotation); error > kRotationTolerance) {
    return field_error(
        index, "object_rotation is not a rotation (off by " + shortest_text(error) + "; R·Rᵀ must be I, det R 1)");
  }
  try {
    checked.tau_approach = q.approach.tau.empty() ? tau_uniform(64) : q.approach.tau;
    validate_tau(checked.tau_approach, "approach tau");
    checked.tau_manipulation = q.manipulation.tau.empty() ? tau_uniform(64) : q.manipulation.tau;
    validate_tau(checked.tau_manipulation, "manipulation tau");
  } catch (const Error& e) {
    return field_error(index, e.what());
  }
  for (const SegmentTiming* t : {&q.approach, &q.manipulation}) {
    if (!(t->duration_seconds > 0) || !(t->duration_seconds <= kMaxSegmentSeconds)) {
      return field_error(index, std::string(t == &q.approach ? "approach" : "manipulation") +
                                    " duration_seconds must be in (0, " + shortest_text(kMaxSegmentSeconds) +
                                    "], not " + shortest_text(t->duration_seconds));
    }
  }
  return {};
}

}  // namespace toho::runtime
