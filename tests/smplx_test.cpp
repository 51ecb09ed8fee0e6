// SMPL-X release files through the real loader: synthetic files with exactly the public
// schema (python/tools/make_synthetic_smplx.py, written by the ctest fixture smplx.synthetic),
// and broken ones written here, each with the error the user gets.
#include <unistd.h>
#include <cmath>
#include <filesystem>
#include <fstream>

#include "tests/expect_close.hpp"
#include "tests/expect_error.hpp"
#include "tests/vulkan_fixture.hpp"

namespace toho::testing {
namespace {

const std::filesystem::path kSynthetic = TOHO_SYNTHETIC_SMPLX_DIR;

std::filesystem::path synthetic(const std::string& name) {
  const auto path = kSynthetic / name;
  if (!std::filesystem::exists(path)) {
    throw Error(path.string() +
                " is missing: ctest's smplx.synthetic fixture writes it (needs /usr/bin/python3 with numpy)");
  }
  return path;
}

TEST(SmplxLoader, LoadsTheVersion10AndVersion11Schemas) {
  for (const char* name : {"SMPLX_NEUTRAL_v10_stored.npz", "SMPLX_NEUTRAL_v11_deflate.npz"}) {
    SCOPED_TRACE(name);
    const BodyModel body = load_smplx(synthetic(name));
    EXPECT_EQ(body.vertex_count, 10475u);
    EXPECT_EQ(body.triangle_count(), 20908u);
    EXPECT_EQ(body.shape_count, kBodyShapes);
    EXPECT_EQ(body.posedirs.size(), size_t{10475} * 3 * kPoseFeatures);
    EXPECT_EQ(body.gender, "neutral");
    EXPECT_EQ(body.parents, std::vector<int32_t>(kSmplxParents.begin(), kSmplxParents.end()));
    EXPECT_EQ(body.markers.right_fingertips, (std::array<uint32_t, 5>{8079, 7669, 7794, 7905, 8022}));

    // The first 10 shape directions and the folded joint regressor, from the file's arrays.
    NpzReader npz = NpzReader::open(synthetic(name));
    const std::vector<double> v_template = npy_to_double(npz.read("v_template"), "v_template");
    const std::vector<double> shapedirs = npy_to_double(npz.read("shapedirs"), "shapedirs");
    const std::vector<double> regressor = npy_to_double(npz.read("J_regressor"), "J_regressor");
    const size_t shapes_in_file = shapedirs.size() / (10475 * 3);
    EXPECT_EQ(shapes_in_file, std::string(name).find("v10") != std::string::npos ? 20u : 400u);
    for (size_t row : {size_t{0}, size_t{12345}, size_t{31424}}) {
      for (uint32_t k = 0; k < kBodyShapes; ++k) {
        ASSERT_EQ(body.shapedirs[row * kBodyShapes + k], static_cast<float>(shapedirs[row * shapes_in_file + k]));
      }
    }
    std::vector<float> joints(kBodyJoints * 3);
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      for (int c = 0; c < 3; ++c) {
        double x = 0;
        for (size_t v = 0; v < 10475; ++v) x += regressor[j * 10475 + v] * v_template[v * 3 + c];
        joints[j * 3 + c] = static_cast<float>(x);
      }
    }
    expect_close(body.joint_template, joints, 1e-6f, 1e-6f, "J_regressor · v_template");
  }
}

TEST(SmplxLoader, StoredDeflatedFloat32AndFloat64GiveTheSameModel) {
  const BodyModel stored = load_smplx(synthetic("SMPLX_NEUTRAL_v10_stored.npz"));
  const BodyModel deflated = load_smplx(synthetic("SMPLX_NEUTRAL_v10_deflate.npz"));
  EXPECT_EQ(stored.v_template, deflated.v_template);
  EXPECT_EQ(stored.shapedirs, deflated.shapedirs);
  EXPECT_EQ(stored.posedirs, deflated.posedirs);
  EXPECT_EQ(stored.skin_weights, deflated.skin_weights);
  EXPECT_EQ(stored.joint_template, deflated.joint_template);
  EXPECT_EQ(stored.faces, deflated.faces);
  const BodyModel f4 = load_smplx(synthetic("SMPLX_NEUTRAL_v10_f4.npz"));
  expect_close(f4.v_template, stored.v_template, 1e-6f, 1e-6f, "f4 v_template");
  expect_close(f4.joint_template, stored.joint_template, 1e-5f, 1e-5f, "f4 joint_template");
}

// The whole body pass with pose correctives, on the synthetic file: Vulkan against cpu.
class SmplxRigTest : public VulkanTest {};

TEST_F(SmplxRigTest, VulkanMatchesCpuWithPoseCorrectives) {
  const BodyModel body = load_smplx(synthetic("SMPLX_NEUTRAL_v11_deflate.npz"));
  auto cpu = make_cpu_backend();
  auto vulkan = make_vulkan_backend(context());
  std::vector<float> betas(kBodyShapes);
  for (uint32_t k = 0; k < kBodyShapes; ++k) betas[k] = 0.3f * static_cast<float>(k) - 1.0f;
  std::vector<float> rotations = preset_pose("demo");
  const std::vector<float> rest = preset_pose("rest");
  rotations.insert(rotations.end(), rest.begin(), rest.end());
  const std::vector<float> translations = {0.1f, 0.9f, -0.3f, 0, 0, 0};
  const std::vector<FramePiece> pieces = {{0, 0, 2}};
  std::vector<float> outputs[2][2];
  Backend* backends[2] = {cpu.get(), vulkan.get()};
  for (int b = 0; b < 2; ++b) {
    Backend& backend = *backends[b];
    auto upload = [&](std::span<const float> values) {
      Tensor t = backend.create_tensor(values.size());
      backend.write(t, values);
      return t;
    };
    BodyRig rig(backend, body);
    const BodyShapes shapes = rig.shape(upload(betas), 1, true);
    const BodyFrames frames = rig.pose(shapes, pieces, 2, upload(rotations), upload(translations), {true, true});
    for (int i = 0; i < 2; ++i) {
      const Tensor& t = i == 0 ? frames.markers : frames.mesh;
      outputs[b][i].resize(t.size());
      backend.read(t, outputs[b][i]);
    }
  }
  expect_close(outputs[1][0], outputs[0][0], 1e-5f, 1e-5f, "markers");
  expect_close(outputs[1][1], outputs[0][1], 1e-5f, 1e-5f, "mesh");
}

// A SMPL-X-like file with one thing broken, written with the engine's own npz writer.
class BrokenSmplx : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() / ("toho_smplx_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  // A tiny valid-looking model of `v` vertices; `skip` leaves one key out, `override_key`
  // replaces it with an array of `override_shape`.
  std::filesystem::path write(uint32_t v, const std::string& skip = "", const std::string& override_key = "",
                              std::vector<uint64_t> override_shape = {}) {
    const auto path = dir_ / "SMPLX_MALE.npz";
    NpzWriter npz(path, NpzCompression::stored);
    auto add = [&](const std::string& key, std::vector<uint64_t> shape, float fill) {
      if (key == skip) return;
      if (key == override_key) shape = override_shape;
      uint64_t count = 1;
      for (uint64_t d : shape) count *= d;
      npz.add(key, shape, std::span<const float>(std::vector<float>(count, fill)));
    };
    add("v_template", {v, 3}, 0.1f);
    add("shapedirs", {v, 3, 20}, 0.0f);
    add("posedirs", {v, 3, kPoseFeatures}, 0.0f);
    add("J_regressor", {kBodyJoints, v}, 1.0f / static_cast<float>(v));
    add("weights", {v, kBodyJoints}, 1.0f / kBodyJoints);
    if (skip != "f") {
      std::vector<uint32_t> faces = {0, 1, 2};
      if (override_key == "f") faces[1] = v + 5;
      npz.add("f", std::vector<uint64_t>{1, 3}, std::span<const uint32_t>(faces));
    }
    if (skip != "kintree_table") {
      std::vector<int64_t> kintree(2 * kBodyJoints);
      for (uint32_t j = 0; j < kBodyJoints; ++j)
        kintree[j] = j == 0 ? 4294967295ll : kSmplxParents[j], kintree[kBodyJoints + j] = j;
      if (override_key == "kintree_table") kintree[22] = 12;
      npz.add("kintree_table", std::vector<uint64_t>{2, kBodyJoints}, std::span<const int64_t>(kintree));
    }
    npz.commit();
    return path;
  }
  std::filesystem::path dir_;
};

TEST_F(BrokenSmplx, ErrorsNameTheKeyAndTheFile) {
  expect_error_containing([&] { load_smplx(write(120, "posedirs")); }, "SMPLX_MALE.npz: key 'posedirs' is missing");
  expect_error_containing(
      [&] {
        load_smplx(write(120, "", "shapedirs", {120, 3}));
      },
      "SMPLX_MALE.npz: key 'shapedirs' has shape (120, 3), expected (120, 3, shapes)");
  expect_error_containing(
      [&] {
        load_smplx(write(120, "", "shapedirs", {120, 3, 4}));
      },
      "key 'shapedirs' has 4 shape directions, the engine needs 10");
  expect_error_containing(
      [&] {
        load_smplx(write(120, "", "J_regressor", {24, 120}));
      },
      "key 'J_regressor' has shape (24, 120), expected (55, 120), dense");
  expect_error_containing(
      [&] {
        load_smplx(write(120, "", "weights", {120, 52}));
      },
      "key 'weights' has shape (120, 52)");
  expect_error_containing([&] { load_smplx(write(120, "", "f")); }, "key 'f' names vertex 125 of 120");
  expect_error_containing([&] { load_smplx(write(120, "", "kintree_table")); },
                          "joint 22 (jaw) has parent 12, SMPL-X's is 15");
  // A mesh too small for the SMPL-X marker ids.
  expect_error_containing([&] { load_smplx(write(100)); }, "marker 'right_thumb_tip' names vertex 8079 of 100");
  expect_error_containing([&] { load_smplx(dir_ / "absent.npz"); }, "absent.npz");
}

TEST_F(BrokenSmplx, TheGenderComesFromTheFileName) { EXPECT_EQ(load_smplx(write(9000)).gender, "male"); }

TEST_F(BrokenSmplx, MarkerFilesOverrideAndReportTheirErrors) {
  const auto model = write(9000);
  auto marker_file = [&](const std::string& text) {
    const auto path = dir_ / "markers.json";
    std::ofstream(path) << text;
    return path;
  };
  const BodyModel body = load_smplx(model, {marker_file(R"({"right_palm": 42, "extras": {"nose": 7}})")});
  EXPECT_EQ(body.markers.right_palm, 42u);
  ASSERT_EQ(body.markers.extras.size(), 1u);
  EXPECT_EQ(body.markers.extras[0].name, "nose");
  EXPECT_EQ(body.markers.names().back(), "nose");
  expect_error_containing([&] { load_smplx(model, {marker_file(R"({"right_palm": 9000})")}); },
                          "markers.json: 'right_palm' must be a vertex index in [0, 9000), not 9000");
  expect_error_containing([&] { load_smplx(model, {marker_file(R"({"right_fingertips": [1, 2]})")}); },
                          "'right_fingertips' must be a list of 5 vertex indices");
  expect_error_containing([&] { load_smplx(model, {marker_file(R"({"left_palm": 3})")}); },
                          "'left_palm' is not a marker key");
  expect_error_containing([&] { load_smplx(model, {marker_file("{nope")}); }, "markers.json: not valid JSON");
}

}  // namespace
}  // namespace toho::testing
