#include "cli/start_pose.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/json_floats.hpp"
#include "cli/start_pose_file.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho::cli {
namespace {

using nlohmann::json;

std::vector<float> pose_6d_from_axis_angle(const std::vector<float>& axis_angle, const std::string& path) {
  std::vector<float> pose_6d;
  for (size_t joint = 0; joint < kBodyJoints; ++joint) {
    const auto r6 = rot6d_from_rotation(
        rotation_from_axis_angle({axis_angle[3 * joint], axis_angle[3 * joint + 1], axis_angle[3 * joint + 2]}));
    for (size_t i = 0; i < 6; ++i) {
      if (!std::isfinite(r6[i])) throw Error(path + ": the pose of joint " + std::to_string(joint) + " is not finite");
      pose_6d.push_back(r6[i]);
    }
  }
  return pose_6d;
}

StartPose read_json_start_pose(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw Error(path + ": cannot open the start pose file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const json j = weights::parse_bounded_json(text, path);
  StartPose out;
  if (j.contains("translation"))
    read_floats<Error>(j["translation"], path + ": 'translation'", out.translation.emplace());
  if (j.contains("pose_6d")) {
    std::array<float, 6 * kBodyJoints> six{};
    read_floats<Error>(j["pose_6d"], path + ": 'pose_6d'", six);
    out.pose_6d = std::make_shared<const std::vector<float>>(six.begin(), six.end());
    return out;
  }
  if (!j.contains("pose_axis_angle")) throw Error(path + ": needs 'pose_axis_angle' (165 numbers) or 'pose_6d' (330)");
  std::array<float, 3 * kBodyJoints> axis_angle{};
  read_floats<Error>(j["pose_axis_angle"], path + ": 'pose_axis_angle'", axis_angle);
  out.pose_6d = std::make_shared<const std::vector<float>>(
      pose_6d_from_axis_angle(std::vector<float>(axis_angle.begin(), axis_angle.end()), path));
  return out;
}

bool ends_with(const std::string& text, std::string_view suffix) {
  return text.size() > suffix.size() && text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

}  // namespace

std::vector<float> start_pose_preset(const std::string& name) {
  if (name != "stand" && name != "rest") {
    throw UsageError("'" + name + "' is not a start pose preset (stand, rest) or a .npz or .json file");
  }
  const std::vector<float> rotations = preset_pose(name);
  std::vector<float> pose_6d;
  for (size_t j = 0; j < kBodyJoints; ++j) {
    Matrix3 r;
    std::copy_n(rotations.begin() + static_cast<std::ptrdiff_t>(9 * j), 9, r.begin());
    const auto r6 = rot6d_from_rotation(r);
    pose_6d.insert(pose_6d.end(), r6.begin(), r6.end());
  }
  return pose_6d;
}

bool is_npz_start_pose(const std::string& source) { return ends_with(source, ".npz"); }

const StartPose& StartPoses::get(const std::string& source, const std::string& up) {
  const auto known = loaded_.find({source, up});
  if (known != loaded_.end()) return known->second;
  StartPose pose;
  if (is_npz_start_pose(source)) {
    StartPoseFile file = read_start_pose_npz(source, up, body_);
    pose.pose_6d = std::make_shared<const std::vector<float>>(pose_6d_from_axis_angle(file.axis_angle, source));
    pose.translation = file.translation;
  } else if (ends_with(source, ".json") || std::filesystem::is_regular_file(source)) {
    pose = read_json_start_pose(source);
  } else {
    pose.pose_6d = std::make_shared<const std::vector<float>>(start_pose_preset(source));
  }
  return loaded_.emplace(std::pair{source, up}, std::move(pose)).first->second;
}

}  // namespace toho::cli
