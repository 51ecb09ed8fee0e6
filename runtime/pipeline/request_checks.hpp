#pragma once
// The checks a GenerateRequest passes before it runs, each failing with one message that names
// the request ("request 3: start_pose has ..."), and the defaults they settle on the way.
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "toho/generator.hpp"
#include "toho/model.hpp"

namespace toho::runtime {

// The sizes of the keyframes this model makes (MotionKeyframes): stage 1's row, one of stage 2's.
struct KeyframeSizes {
  uint32_t sampler_output = 0, goal_output = 0;
};

// What a request that passed holds, its defaults filled in.
struct CheckedRequest {
  uint32_t task = 0;                                  // within the model's tasks
  std::vector<float> start_pose;                      // 6D per joint: the request's, else every joint at rest
  std::vector<float> tau_approach, tau_manipulation;  // the request's, else 64 uniform; both valid
};

// Empty when request `index` can run (`checked` then filled), else why not.
std::string check_request(const GenerateRequest& q, size_t index, const ModelManifest& model,
                          const KeyframeSizes& keyframe_sizes, CheckedRequest& checked);

}  // namespace toho::runtime
