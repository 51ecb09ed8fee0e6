#pragma once
// Named whole-body poses (local rotations of the 55 joints, row-major 3x9 each), for the
// CLI, the docs' pictures and tests: "rest" (SMPL-X's T-pose), "stand" (arms beside the body:
// the start pose of the procedural training data and of `toho generate`) and "demo" (arms
// lowered, one elbow and knee bent, right fingers curled as if holding something).
#include <string_view>
#include <vector>

namespace toho {

// 55 x 9 floats; throws toho::Error naming the known presets for any other name.
std::vector<float> preset_pose(std::string_view name);

}  // namespace toho
