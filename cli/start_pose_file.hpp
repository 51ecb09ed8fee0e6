#pragma once
// A start pose from a motion .npz (AMASS's or toho's), frame 0, placed in toho's y-up world:
// the file's up axis from its `up_axis` key (toho's y-up export), else from --start-up, else
// from frame 0 itself (the body's up, SMPL-X's +y, must point along +y or +z), and a z-up file
// turned by kYUpToZUp's inverse. A file it cannot place is refused, naming what to pass.
#include <array>
#include <optional>
#include <string>
#include <vector>

#include "toho/body.hpp"

namespace toho::cli {

struct StartPoseFile {
  std::vector<float> axis_angle;                    // 55 x 3, y up
  std::optional<std::array<float, 3>> translation;  // SMPL-X transl, y up; none without `trans`
  char up = 'y';                                    // the file's up axis, as found or told
};

// `up`: "auto" (the key, else frame 0), "y" or "z". `body`: the one the request runs, whose
// shaped pelvis J_0 (at the file's own betas, its first kBodyShapes) a z-up transl turns about:
// transl_y = Cᵀ·(J_0 + transl_z) - J_0. Throws toho::Error naming the file and the key.
StartPoseFile read_start_pose_npz(const std::string& path, const std::string& up, const BodyModel& body);

// --start-up's values.
bool is_start_up(const std::string& text);

}  // namespace toho::cli
