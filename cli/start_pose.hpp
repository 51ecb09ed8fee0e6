#pragma once
// Where a request's human starts: its pose (a preset or a file) and, when none is given, the
// translation that stands it on the ground.
#include <array>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "toho/toho.hpp"

namespace toho::cli {

// A start pose preset ("stand", "rest"; include/toho/body_pose.hpp) as 55 x 6 (6D rows).
// Throws UsageError naming the presets for another name.
std::vector<float> start_pose_preset(const std::string& name);

// A start pose and the translation its file gives (none for a preset or a file without one).
struct StartPose {
  std::shared_ptr<const std::vector<float>> pose_6d;  // 55 x 6
  std::optional<std::array<float, 3>> translation;
};

// Start poses by source, each read once however many requests name it: a preset (stand,
// rest), or a file: .npz (AMASS: poses (N,165) axis-angle and trans (N,3); frame 0; its up
// axis found or told by `up`, auto|y|z, and a z-up file turned to y up about `body`'s pelvis:
// cli/start_pose_file.hpp) or .json, y up ({"pose_axis_angle": [165] | "pose_6d": [330],
// "translation": [3]}). Errors name the presets or the file.
class StartPoses {
 public:
  explicit StartPoses(const BodyModel& body) : body_(body) {}
  const StartPose& get(const std::string& source, const std::string& up = "auto");

 private:
  const BodyModel& body_;
  std::map<std::pair<std::string, std::string>, StartPose> loaded_;
};

// True for a source StartPoses reads as a .npz file (the one kind --start-up applies to).
bool is_npz_start_pose(const std::string& source);

}  // namespace toho::cli
