#include "runtime/pipeline/request_checks.hpp"

#include <algorithm>
#include <cmath>

#include "toho/error.hpp"
#include "toho/tau_schedule.hpp"

namespace toho::runtime {
namespace {

std::string field_error(size_t index, const std::string& what) {
  return "request " + std::to_string(index) + ": " + what;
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
  for (float v : q.object_rotation) {
    if (!std::isfinite(v)) return field_error(index, "object_rotation is not finite");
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
    if (!(t->duration_seconds > 0) || !std::isfinite(t->duration_seconds)) {
      return field_error(index, std::string(t == &q.approach ? "approach" : "manipulation") +
                                    " duration_seconds must be finite and > 0");
    }
  }
  return {};
}

}  // namespace toho::runtime
