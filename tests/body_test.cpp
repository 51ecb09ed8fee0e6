// The body ops and rig (FK, pose correctives, LBS) on both backends: against a double-precision
// SMPL-X reference written here from the formulas, and the known answers of skinning (rest pose,
// one joint, a rigid root motion). Vulkan against cpu: tests/op_parity_test.cpp.
#include <array>
#include <cmath>
#include <random>

#include "tests/backend_fixture.hpp"
#include "tests/expect_close.hpp"
#include "tests/expect_error.hpp"
#include "tests/random_body.hpp"

namespace toho::testing {
namespace {

using Matrix = std::array<double, 9>;  // row-major

Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}

// Rodrigues' formula: a rotation of `angle` about the unit `axis`.
Matrix axis_angle(std::array<double, 3> axis, double angle) {
  const double n = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
  const double x = axis[0] / n, y = axis[1] / n, z = axis[2] / n;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  return {t * x * x + c,     t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
          t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c};
}

std::vector<float> random_rotations(size_t count, std::mt19937& rng, double max_angle) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<float> out;
  for (size_t i = 0; i < count; ++i) {
    const Matrix r = axis_angle({u(rng), u(rng), u(rng)}, max_angle * u(rng));
    out.insert(out.end(), r.begin(), r.end());
  }
  return out;
}

std::vector<float> identity_rotations(size_t count) {
  std::vector<float> out;
  for (size_t i = 0; i < count; ++i) out.insert(out.end(), {1, 0, 0, 0, 1, 0, 0, 0, 1});
  return out;
}

struct Posed {
  std::vector<double> joints;    // 55 x 3
  std::vector<double> vertices;  // V x 3
};

// SMPL-X's forward pass as the smplx package writes it (lbs.py), dense, in double.
Posed reference_pose(const BodyModel& body, const float* betas, const float* rotations, const float* translation) {
  const uint32_t v_count = body.vertex_count;
  std::vector<double> shaped(size_t{v_count} * 3), rest(size_t{kBodyJoints} * 3);
  for (size_t i = 0; i < shaped.size(); ++i) {
    shaped[i] = body.v_template[i];
    for (uint32_t k = 0; k < kBodyShapes; ++k) shaped[i] += double{betas[k]} * body.shapedirs[i * kBodyShapes + k];
  }
  for (size_t i = 0; i < rest.size(); ++i) {
    rest[i] = body.joint_template[i];
    for (uint32_t k = 0; k < kBodyShapes; ++k) rest[i] += double{betas[k]} * body.joint_shapedirs[i * kBodyShapes + k];
  }
  if (!body.posedirs.empty()) {
    std::vector<double> features(kPoseFeatures);
    for (uint32_t j = 1; j < kBodyJoints; ++j)
      for (int k = 0; k < 9; ++k) features[(j - 1) * 9 + k] = rotations[9 * j + k] - (k % 4 == 0 ? 1.0 : 0.0);
    for (size_t i = 0; i < shaped.size(); ++i)
      for (uint32_t p = 0; p < kPoseFeatures; ++p) shaped[i] += features[p] * body.posedirs[i * kPoseFeatures + p];
  }
  std::vector<Matrix> g_rot(kBodyJoints);
  std::vector<std::array<double, 3>> g_t(kBodyJoints);
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    Matrix local;
    std::copy_n(rotations + 9 * j, 9, local.begin());
    const int p = body.parents[j];
    if (p < 0) {
      g_rot[j] = local;
      g_t[j] = {rest[0], rest[1], rest[2]};
    } else {
      g_rot[j] = multiply(g_rot[p], local);
      for (int i = 0; i < 3; ++i) {
        double t = g_t[p][i];
        for (int k = 0; k < 3; ++k) t += g_rot[p][3 * i + k] * (rest[3 * j + k] - rest[3 * p + k]);
        g_t[j][i] = t;
      }
    }
  }
  Posed out;
  for (uint32_t j = 0; j < kBodyJoints; ++j)
    for (int i = 0; i < 3; ++i) out.joints.push_back(g_t[j][i] + translation[i]);
  for (uint32_t v = 0; v < v_count; ++v) {
    for (int i = 0; i < 3; ++i) {
      double x = 0;
      for (uint32_t j = 0; j < kBodyJoints; ++j) {
        const double w = body.skin_weights[size_t{v} * kBodyJoints + j];
        if (w == 0) continue;
        double y = g_t[j][i];
        for (int k = 0; k < 3; ++k) y += g_rot[j][3 * i + k] * (shaped[3 * v + k] - rest[3 * j + k]);
        x += w * y;
      }
      out.vertices.push_back(x + translation[i]);
    }
  }
  return out;
}

std::vector<float> to_float(const std::vector<double>& values) { return {values.begin(), values.end()}; }

using BodyTest = BackendTest;

// The host's axis-angle (the AMASS npz and JSON exports) over the whole range, π included:
// near π the antisymmetric part vanishes and the axis must come from the symmetric part.
TEST(RotationTest, AxisAngleRoundTripsUpToPi) {
  std::mt19937 rng(11);
  std::normal_distribution<float> n;
  const float pi = 3.14159265f;
  const std::vector<float> angles = {0.0f,  1e-7f, 1e-3f, 0.5f,   1.5f,    2.9f, 3.0f,
                                     3.05f, 3.1f,  3.12f, 3.135f, 3.1413f, pi};
  for (int trial = 0; trial < 40; ++trial) {
    std::array<float, 3> axis{n(rng), n(rng), n(rng)};
    const float len = std::sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    for (float a : angles) {
      const AxisAngle v{axis[0] / len * a, axis[1] / len * a, axis[2] / len * a};
      const Matrix3 r = rotation_from_axis_angle(v);
      const AxisAngle back = axis_angle_from_rotation(r);
      const Matrix3 again = rotation_from_axis_angle(back);
      for (int k = 0; k < 9; ++k) ASSERT_NEAR(again[k], r[k], 2e-6f) << "angle " << a << " entry " << k;
      const float back_angle = std::sqrt(back[0] * back[0] + back[1] * back[1] + back[2] * back[2]);
      ASSERT_LE(back_angle, pi + 1e-5f);
    }
  }
}

TEST_P(BodyTest, Rot6dRoundTripsAndOrthonormalizes) {
  std::mt19937 rng(5);
  const size_t count = 1001;  // not a multiple of the workgroup
  const std::vector<float> rotations = random_rotations(count, rng, 3.0);
  std::vector<float> six;
  for (size_t i = 0; i < count; ++i) six.insert(six.end(), &rotations[9 * i], &rotations[9 * i + 6]);
  const Tensor in = upload(six);
  Tensor out = backend_->create_tensor(count * 9);
  backend_->rot6d_to_matrix({static_cast<uint32_t>(count)}, {&in, &out});
  expect_close(download(out), rotations, 2e-6f, 0.0f, "decode(encode(R)) = R");

  // Any 6D with independent halves decodes to a proper rotation.
  std::uniform_real_distribution<float> u(-2.0f, 2.0f);
  std::vector<float> raw(6 * count);
  for (auto& x : raw) x = u(rng);
  const Tensor raw_in = upload(raw);
  backend_->rot6d_to_matrix({static_cast<uint32_t>(count)}, {&raw_in, &out});
  const std::vector<float> m = download(out);
  for (size_t i = 0; i < count; ++i) {
    const float* r = &m[9 * i];
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const float d = r[3 * a] * r[3 * b] + r[3 * a + 1] * r[3 * b + 1] + r[3 * a + 2] * r[3 * b + 2];
        ASSERT_NEAR(d, a == b ? 1.0f : 0.0f, 1e-5f) << "rotation " << i;
      }
    const float det =
        r[0] * (r[4] * r[8] - r[5] * r[7]) - r[1] * (r[3] * r[8] - r[5] * r[6]) + r[2] * (r[3] * r[7] - r[4] * r[6]);
    ASSERT_NEAR(det, 1.0f, 1e-5f) << "rotation " << i;
  }
}

TEST_P(BodyTest, MatchesTheDoublePrecisionReference) {
  const BodyModel body = random_body(301, 7, /*correctives=*/true);
  std::mt19937 rng(11);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  // Three sequences, ragged: 5, 1 and 9 frames, the middle one first in the buffers.
  const std::vector<FramePiece> pieces = {{0, 1, 5}, {1, 0, 1}, {2, 6, 9}};
  const uint32_t rows = 15, sequences = 3;
  std::vector<float> betas(sequences * kBodyShapes), translations(rows * 3);
  for (auto& b : betas) b = 2.0f * u(rng);
  for (auto& t : translations) t = u(rng);
  const std::vector<float> rotations = random_rotations(size_t{rows} * kBodyJoints, rng, 0.8);

  BodyRig rig(*backend_, body);
  const Tensor betas_t = upload(betas), rotations_t = upload(rotations), translations_t = upload(translations);
  const BodyShapes shapes = rig.shape(betas_t, sequences, true);
  const BodyFrames frames = rig.pose(shapes, pieces, rows, rotations_t, translations_t, {true, true});
  const std::vector<float> joints = download(frames.joints), markers = download(frames.markers),
                           mesh = download(frames.mesh);
  const std::vector<uint32_t> marker_ids = body.markers.vertices();
  for (const FramePiece& piece : pieces) {
    for (uint32_t r = piece.first_row; r < piece.first_row + piece.rows; ++r) {
      const Posed want = reference_pose(body, &betas[piece.sequence * kBodyShapes],
                                        &rotations[size_t{r} * kBodyJoints * 9], &translations[3 * r]);
      const std::string at = "row " + std::to_string(r);
      expect_close(std::span(joints).subspan(size_t{r} * kBodyJoints * 3, kBodyJoints * 3), to_float(want.joints),
                   1e-5f, 1e-5f, at + " joints");
      expect_close(std::span(mesh).subspan(size_t{r} * body.vertex_count * 3, body.vertex_count * 3),
                   to_float(want.vertices), 1e-5f, 1e-5f, at + " mesh");
      std::vector<float> want_markers;
      for (uint32_t id : marker_ids)
        want_markers.insert(want_markers.end(), &want.vertices[3 * id], &want.vertices[3 * id + 3]);
      expect_close(std::span(markers).subspan(size_t{r} * marker_ids.size() * 3, marker_ids.size() * 3), want_markers,
                   1e-5f, 1e-5f, at + " markers");
    }
  }
}

TEST_P(BodyTest, RestPoseGivesTheTemplatePlusTheShapeBlend) {
  const BodyModel& body = procedural_body();
  std::vector<float> betas(2 * kBodyShapes);
  for (uint32_t k = 0; k < kBodyShapes; ++k) betas[kBodyShapes + k] = (k % 2 ? -1.5f : 1.5f);
  BodyRig rig(*backend_, body);
  const Tensor betas_t = upload(betas);
  const std::vector<FramePiece> pieces = {{0, 0, 1}, {1, 1, 1}};
  const Tensor rotations = upload(identity_rotations(2 * kBodyJoints));
  const Tensor translations = upload(std::vector<float>(6, 0.0f));
  const BodyShapes shapes = rig.shape(betas_t, 2, true);
  const BodyFrames frames = rig.pose(shapes, pieces, 2, rotations, translations, {true, true});
  const std::vector<float> mesh = download(frames.mesh), joints = download(frames.joints);
  for (uint32_t s = 0; s < 2; ++s) {
    std::vector<float> want_mesh(body.v_template), want_joints(body.joint_template);
    for (size_t i = 0; i < want_mesh.size(); ++i)
      for (uint32_t k = 0; k < kBodyShapes; ++k)
        want_mesh[i] += betas[s * kBodyShapes + k] * body.shapedirs[i * kBodyShapes + k];
    for (size_t i = 0; i < want_joints.size(); ++i)
      for (uint32_t k = 0; k < kBodyShapes; ++k)
        want_joints[i] += betas[s * kBodyShapes + k] * body.joint_shapedirs[i * kBodyShapes + k];
    expect_close(std::span(mesh).subspan(size_t{s} * body.vertex_count * 3, want_mesh.size()), want_mesh, 2e-6f, 1e-6f,
                 "rest mesh of sequence " + std::to_string(s));
    expect_close(std::span(joints).subspan(size_t{s} * kBodyJoints * 3, want_joints.size()), want_joints, 2e-6f, 1e-6f,
                 "rest joints of sequence " + std::to_string(s));
  }
}

TEST_P(BodyTest, RotatingOneJointMovesOnlyTheVerticesItSkins) {
  const BodyModel& body = procedural_body();
  constexpr uint32_t kLeftElbow = 18;
  // The elbow's subtree: the wrist and the fingers.
  std::vector<bool> moved_joint(kBodyJoints, false);
  moved_joint[kLeftElbow] = true;
  for (uint32_t j = kLeftElbow + 1; j < kBodyJoints; ++j)
    moved_joint[j] = body.parents[j] >= 0 && moved_joint[body.parents[j]];
  std::vector<float> rotations = identity_rotations(kBodyJoints);
  const Matrix bend = axis_angle({0, 1, 0}, 1.0);
  std::copy(bend.begin(), bend.end(), rotations.begin() + 9 * kLeftElbow);
  BodyRig rig(*backend_, body);
  const Tensor betas = upload(std::vector<float>(kBodyShapes, 0.0f));
  const std::vector<FramePiece> pieces = {{0, 0, 1}};
  const BodyShapes shapes = rig.shape(betas, 1, true);
  const BodyFrames frames =
      rig.pose(shapes, pieces, 1, upload(rotations), upload(std::vector<float>(3, 0.0f)), {false, true});
  const std::vector<float> mesh = download(frames.mesh);
  uint32_t still = 0, moving = 0;
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    double weight_moved = 0;
    for (uint32_t j = 0; j < kBodyJoints; ++j)
      weight_moved += moved_joint[j] ? body.skin_weights[size_t{v} * kBodyJoints + j] : 0.0;
    double d = 0;
    for (int c = 0; c < 3; ++c) d = std::max(d, std::fabs(double{mesh[3 * v + c]} - body.v_template[3 * v + c]));
    if (weight_moved == 0) {
      ASSERT_LT(d, 1e-6) << "vertex " << v << " is not skinned to the left arm below the elbow, yet moved";
      ++still;
    } else if (weight_moved > 0.5) {
      ASSERT_GT(d, 1e-3) << "vertex " << v << " is skinned to the left forearm but did not move";
      ++moving;
    }
  }
  EXPECT_GT(still, body.vertex_count / 2);
  EXPECT_GT(moving, 50u);
}

TEST_P(BodyTest, ARootRotationMovesTheBodyRigidly) {
  const BodyModel body = random_body(97, 3, /*correctives=*/true);
  std::vector<float> betas(kBodyShapes, 0.7f);
  std::mt19937 rng(2);
  std::vector<float> rotations = identity_rotations(kBodyJoints);
  const Matrix root = axis_angle({0.3, 1.0, -0.2}, 2.1);
  std::copy(root.begin(), root.end(), rotations.begin());
  const std::vector<float> t = {0.4f, -1.0f, 2.5f};
  BodyRig rig(*backend_, body);
  const std::vector<FramePiece> pieces = {{0, 0, 1}};
  const BodyShapes shapes = rig.shape(upload(betas), 1, true);
  const BodyFrames rest = rig.pose(shapes, pieces, 1, upload(identity_rotations(kBodyJoints)),
                                   upload(std::vector<float>(3, 0.0f)), {false, true});
  const BodyFrames moved = rig.pose(shapes, pieces, 1, upload(rotations), upload(t), {false, true});
  const std::vector<float> before = download(rest.mesh), after = download(moved.mesh), joints = download(rest.joints);
  std::vector<float> want(before.size());
  for (uint32_t v = 0; v < body.vertex_count; ++v)
    for (int i = 0; i < 3; ++i) {
      double x = joints[i] + t[i];
      for (int k = 0; k < 3; ++k) x += root[3 * i + k] * (before[3 * v + k] - joints[k]);
      want[3 * v + i] = static_cast<float>(x);
    }
  expect_close(after, want, 1e-5f, 1e-5f, "root-rotated mesh");
}

TEST_P(BodyTest, BadInputsAreNamed) {
  const BodyModel body = random_body(20, 1, false);
  const Tensor rotations = upload(identity_rotations(2 * kBodyJoints));
  const Tensor translations = upload(std::vector<float>(6, 0.0f));
  const Tensor rest = upload(body.joint_template);
  Tensor joints = backend_->create_tensor(2 * kBodyJoints * 3),
         transforms = backend_->create_tensor(2 * kBodyJoints * 12);
  std::vector<int32_t> parents(kSmplxParents.begin(), kSmplxParents.end());
  const std::vector<FramePiece> pieces = {{0, 0, 2}};
  const ForwardKinematicsOperands fk_ops{&rotations, &translations, &rest, &joints, &transforms, nullptr};
  parents[7] = 9;
  expect_error_containing(
      [&] {
        backend_->forward_kinematics({pieces, 2, 1, parents, false}, fk_ops);
      },
      "forward_kinematics: parents[7] = 9; each parent must come before its child");
  parents[7] = 4;
  const std::vector<FramePiece> past = {{0, 1, 2}};
  expect_error_containing(
      [&] {
        backend_->forward_kinematics({past, 2, 1, parents, false}, fk_ops);
      },
      "piece 0 (rows 1..3) runs past the 2 rows");
  expect_error_containing(
      [&] {
        backend_->forward_kinematics({pieces, 2, 1, parents, true}, fk_ops);
      },
      "operand 'pose_features'");
  const Tensor small = upload(std::vector<float>(5, 0.0f));
  Tensor posed = backend_->create_tensor(2 * 20 * 3);
  expect_error_containing(
      [&] {
        backend_->skin({pieces, 2, 1, 20, 56, false}, {&small, &small, &small, nullptr, &transforms, &posed});
      },
      "influences 56 is more than the 55 joints");
  expect_error_containing(
      [&] {
        backend_->skin({pieces, 2, 1, 20, 4, false}, {&small, &small, &small, nullptr, &transforms, &posed});
      },
      "operand 'shaped'");
  expect_error_containing([&] { backend_->rot6d_to_matrix({3}, {&small, &posed}); }, "operand 'rot6d'");
}

TOHO_BOTH_BACKENDS(BodyTest);

// The procedural body on the Vulkan backend.
using BodyVulkanTest = VulkanTest;

TEST_F(BodyVulkanTest, ProceduralBodyFingertipsFollowTheirFingers) {
  const BodyModel& body = procedural_body();
  ASSERT_NO_THROW(validate_body_model(body));
  auto backend = make_vulkan_backend(context());
  auto upload = [&](std::span<const float> values) {
    Tensor t = backend->create_tensor(values.size());
    backend->write(t, values);
    return t;
  };
  BodyRig rig(*backend, body);
  const std::vector<FramePiece> pieces = {{0, 0, 2}};
  // Frame 0: rest; frame 1: the right index finger curled at its three joints.
  std::vector<float> rotations = identity_rotations(2 * kBodyJoints);
  const Matrix curl = axis_angle({0, 0, 1}, 0.7);
  for (uint32_t j : {40u, 41u, 42u}) std::copy(curl.begin(), curl.end(), rotations.begin() + 9 * (kBodyJoints + j));
  const BodyShapes shapes = rig.shape(upload(std::vector<float>(kBodyShapes, 0.0f)), 1, false);
  const BodyFrames frames = rig.pose(shapes, pieces, 2, upload(rotations), upload(std::vector<float>(6, 0.0f)));
  std::vector<float> markers(frames.markers.size());
  backend->read(frames.markers, markers);
  const uint32_t m = rig.marker_count();
  auto moved = [&](uint32_t marker) {
    double d = 0;
    for (int c = 0; c < 3; ++c) d += std::pow(markers[(m + marker) * 3 + c] - markers[marker * 3 + c], 2.0);
    return std::sqrt(d);
  };
  EXPECT_GT(moved(2), 0.02) << "the index fingertip did not follow the curled index finger";
  for (uint32_t other : {0u, 1u, 3u, 4u, 5u}) EXPECT_LT(moved(other), 1e-6) << "marker " << other << " moved";
}

}  // namespace
}  // namespace toho::testing
