#include "cli/start_pose_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <glm/glm.hpp>

#include "toho/error.hpp"
#include "toho/motion_export.hpp"
#include "toho/npz.hpp"
#include "toho/rotation.hpp"

namespace toho::cli {
namespace {

// A body counts as upright along an axis when its own up (SMPL-X's +y, turned by the root)
// is within about 37° of it.
constexpr float kUprightCosine = 0.8f;

// Matrix3 is row-major; GLM's matrices are columns.
glm::dmat3 as_glm(const Matrix3& m) {
  glm::dmat3 out;
  for (int row = 0; row < 3; ++row)
    for (int column = 0; column < 3; ++column) out[column][row] = m[3 * row + column];
  return out;
}

Matrix3 from_glm(const glm::dmat3& m) {
  Matrix3 out;
  for (int row = 0; row < 3; ++row)
    for (int column = 0; column < 3; ++column) out[3 * row + column] = static_cast<float>(m[column][row]);
  return out;
}

// Frame 0 of a (N, ...) array as floats.
std::vector<float> npz_frame0(NpzReader& npz, const char* key, const std::string& path) {
  return npy_to_float(npz.read_leading(key, 1), path + ": '" + key + "'");
}

}  // namespace

bool is_start_up(const std::string& text) { return text == "auto" || text == "y" || text == "z"; }

StartPoseFile read_start_pose_npz(const std::string& path, const std::string& up, const BodyModel& body) {
  NpzReader npz = NpzReader::open(path);
  if (!npz.contains("poses")) throw Error(path + ": no 'poses' array (AMASS: poses (N, 165) axis-angle)");
  const NpyHeader h = npz.header("poses");
  if (h.shape.size() != 2 || h.shape[0] == 0 || h.shape[1] != 165) {
    throw Error(path + ": 'poses' has shape " + npy_shape_string(h.shape) + ", expected (N, 165)");
  }
  StartPoseFile out;
  // Frame 0 only: a motion of any length (or a zip bomb of one) costs one frame.
  const auto poses = npz_frame0(npz, "poses", path);
  out.axis_angle.assign(poses.begin(), poses.begin() + 165);
  if (npz.contains("trans")) {
    const NpyHeader t = npz.header("trans");
    if (t.shape.size() != 2 || t.shape[0] == 0 || t.shape[1] != 3) {
      throw Error(path + ": 'trans' has shape " + npy_shape_string(t.shape) + ", expected (N, 3)");
    }
    const auto trans = npz_frame0(npz, "trans", path);
    out.translation.emplace();
    std::copy_n(trans.begin(), 3, out.translation->begin());
  }
  const glm::dmat3 root = as_glm(rotation_from_axis_angle({out.axis_angle[0], out.axis_angle[1], out.axis_angle[2]}));
  const glm::dvec3 body_up = root * glm::dvec3(0, 1, 0);

  // The up axis: the file's key, else what --start-up says, else frame 0's body.
  std::string key_up;
  if (npz.contains("up_axis")) {
    key_up = npy_to_string(npz.read("up_axis", 64), path + ": 'up_axis'");
    if (key_up != "y" && key_up != "z") throw Error(path + ": 'up_axis' is '" + key_up + "', expected 'y' or 'z'");
  }
  if (!key_up.empty() && up != "auto" && up != key_up) {
    throw Error(path + ": 'up_axis' says the file is " + key_up + " up, --start-up says " + up);
  }
  if (!key_up.empty()) {
    out.up = key_up[0];
  } else if (up != "auto") {
    out.up = up[0];
  } else if (body_up[1] >= kUprightCosine) {
    out.up = 'y';
  } else if (body_up[2] >= kUprightCosine) {
    out.up = 'z';
  } else {
    char text[96];
    std::snprintf(text, sizeof text, "(%.2f, %.2f, %.2f)", body_up[0], body_up[1], body_up[2]);
    throw Error(path + ": cannot tell the file's up axis: it has no 'up_axis' key and frame 0's body is upright " +
                "neither along y nor along z (its up points " + text + "); pass --start-up y or --start-up z");
  }
  if (out.up == 'y') return out;

  // z up (AMASS): turn the world by Cᵀ about its origin. The root becomes Cᵀ·R_0, and the
  // pelvis Cᵀ·(J_0 + t), J_0 the body's shaped rest pelvis at the file's betas.
  const glm::dmat3 back = glm::transpose(as_glm(kYUpToZUp));
  const AxisAngle turned = axis_angle_from_rotation(from_glm(back * root));
  std::copy(turned.begin(), turned.end(), out.axis_angle.begin());
  if (out.translation) {
    std::array<float, kBodyShapes> betas{};
    if (npz.contains("betas")) {
      const NpyHeader b = npz.header("betas");
      if (b.shape.size() != 1)
        throw Error(path + ": 'betas' has shape " + npy_shape_string(b.shape) + ", expected (K,)");
      const auto values = npy_to_float(npz.read("betas", 1 << 16), path + ": 'betas'");
      std::copy_n(values.begin(), std::min<size_t>(values.size(), kBodyShapes), betas.begin());
    }
    const uint32_t shapes = std::min(body.shape_count, kBodyShapes);
    glm::dvec3 pelvis{};
    for (int c = 0; c < 3; ++c) {
      const auto row = static_cast<size_t>(c);
      double value = body.joint_template[row];
      for (uint32_t s = 0; s < shapes; ++s)
        value += double{body.joint_shapedirs[row * body.shape_count + s]} * betas[s];
      pelvis[c] = value;
    }
    const auto& t = *out.translation;
    const glm::dvec3 moved = back * (pelvis + glm::dvec3(t[0], t[1], t[2]));
    for (int c = 0; c < 3; ++c) (*out.translation)[static_cast<size_t>(c)] = static_cast<float>(moved[c] - pelvis[c]);
  }
  return out;
}

}  // namespace toho::cli
