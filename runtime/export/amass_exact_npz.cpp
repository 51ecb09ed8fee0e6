// The AMASS-exact .npz export (write_amass_exact_npz, docs/EXPORTS.md, "AMASS-exact .npz"):
// the keys and conventions of AMASS's SMPL-X files (z up, float64, 16 betas) and nothing else.
#include <Eigen/Geometry>
#include <array>
#include <vector>

#include "runtime/export/export_input.hpp"
#include "toho/error.hpp"
#include "toho/motion_export.hpp"
#include "toho/npz.hpp"

namespace toho {
namespace {

constexpr uint64_t kAmassBetas = 16;  // AMASS's SMPL-X files carry 16 shape coefficients
constexpr uint64_t kPoseWidth = 3ull * kBodyJoints;

// The shaped rest pelvis J_0 = joint_template_0 + joint_shapedirs_0 · β, in double: the point
// SMPL-X's root rotation turns about (world pelvis = J_0 + transl).
Eigen::Vector3d shaped_pelvis(const BodyModel& body, const std::array<float, kBodyShapes>& betas) {
  const uint32_t shapes = std::min(body.shape_count, kBodyShapes);
  Eigen::Vector3d j0;
  for (int c = 0; c < 3; ++c) {
    double value = body.joint_template[c];
    const float* row = body.joint_shapedirs.data() + static_cast<size_t>(c) * body.shape_count;
    for (uint32_t s = 0; s < shapes; ++s) value += double{row[s]} * betas[s];
    j0[c] = value;
  }
  return j0;
}

Eigen::Matrix3d y_up_to_z_up() {
  Eigen::Matrix3d c;
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) c(i, k) = kYUpToZUp[static_cast<size_t>(3 * i + k)];
  return c;
}

}  // namespace

void write_amass_exact_npz(const std::filesystem::path& path, const MotionExportInput& input, double frame_rate) {
  exports::check_export_input(path, input);
  exports::check_frame_rate(path, frame_rate);
  const GeneratedMotion& m = *input.motion;
  const uint64_t n = m.frames;
  const Eigen::Matrix3d c = y_up_to_z_up();
  const Eigen::Vector3d j0 = shaped_pelvis(*input.body, input.betas);

  // The world turned about its origin: the root rotation becomes C·R_0 and the pelvis C·(J_0 +
  // t), so transl' = C·(J_0 + t) - J_0; the other joints are local and stay as they are.
  std::vector<double> poses(n * kPoseWidth), trans(n * 3);
  for (uint64_t f = 0; f < n; ++f) {
    for (uint64_t k = 3; k < kPoseWidth; ++k) poses[f * kPoseWidth + k] = m.axis_angle[f * kPoseWidth + k];
    Eigen::Matrix3d r;
    const float* rf = m.rotations.data() + f * kBodyJoints * 9;  // joint 0's, row-major
    for (int i = 0; i < 3; ++i)
      for (int k = 0; k < 3; ++k) r(i, k) = rf[3 * i + k];
    const Eigen::AngleAxisd root(c * r);
    const Eigen::Vector3d aa = root.angle() * root.axis();
    const Eigen::Vector3d t(m.translation[3 * f], m.translation[3 * f + 1], m.translation[3 * f + 2]);
    const Eigen::Vector3d moved = c * (j0 + t) - j0;
    for (int k = 0; k < 3; ++k) {
      poses[f * kPoseWidth + k] = aa[k];
      trans[3 * f + k] = moved[k];
    }
  }
  std::vector<double> betas(kAmassBetas, 0.0);
  std::copy(input.betas.begin(), input.betas.end(), betas.begin());

  NpzWriter npz(path, NpzCompression::stored);
  npz.add_string("gender", input.body->gender);
  npz.add_string("surface_model_type", "smplx");
  npz.add("mocap_frame_rate", std::vector<uint64_t>{}, std::vector<double>{frame_rate});
  // MoSh's time length: the frame count over the frame rate.
  npz.add("mocap_time_length", std::vector<uint64_t>{}, std::vector<double>{static_cast<double>(n) / frame_rate});
  npz.add("trans", std::vector<uint64_t>{n, 3}, trans);
  npz.add("poses", std::vector<uint64_t>{n, kPoseWidth}, poses);
  npz.add("betas", std::vector<uint64_t>{kAmassBetas}, betas);
  npz.add("num_betas", std::vector<uint64_t>{}, std::vector<int64_t>{static_cast<int64_t>(kAmassBetas)});
  // The pose split by part: root 0:3, body 3:66, hands 75:165, jaw 66:69, eyes 69:75.
  auto part = [&](const char* key, uint64_t first, uint64_t width) {
    std::vector<double> out;
    out.reserve(n * width);
    for (uint64_t f = 0; f < n; ++f) {
      const auto begin = poses.begin() + static_cast<std::ptrdiff_t>(f * kPoseWidth + first);
      out.insert(out.end(), begin, begin + static_cast<std::ptrdiff_t>(width));
    }
    npz.add(key, std::vector<uint64_t>{n, width}, out);
  };
  part("root_orient", 0, 3);
  part("pose_body", 3, 63);
  part("pose_hand", 75, 90);
  part("pose_jaw", 66, 3);
  part("pose_eye", 69, 6);
  npz.commit();
}

}  // namespace toho
