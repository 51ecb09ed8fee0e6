// Motion exports (include/toho/motion_export.hpp, docs/EXPORTS.md) of a real motion: the tiny
// fixture model on the cpu backend, the procedural body, the built-in mug. The .glb is read back
// and its skeleton replayed against the generator's own joints; the Khronos validator and numpy
// read the files as users' tools do.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "runtime/export/export_input.hpp"
#include "tests/expect_error.hpp"
#include "toho/motion_export.hpp"
#include "toho/toho.hpp"

namespace toho::testing {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const std::string kSourceDir = TOHO_SOURCE_DIR;
constexpr double kFrameRate = 30.0;

GenerateRequest mug_request(std::shared_ptr<const ObjectShape> mug) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  GenerateRequest q;
  q.task = "lift";
  q.object = std::move(mug);
  q.object_translation = {0.25f, 0.85f, 0.45f};
  q.object_rotation = rotation_from_axis_angle({0.1f, 0.8f, -0.05f});
  for (auto& b : q.betas) b = u(rng);
  const auto root = rot6d_from_rotation(rotation_from_axis_angle({0.0f, 2.2f, 0.0f}));
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    const auto r6 = j == 0 ? root : std::array<float, 6>{1, 0, 0, 0, 1, 0};
    q.start_pose.insert(q.start_pose.end(), r6.begin(), r6.end());
  }
  q.start_translation = {0.4f, 0.02f, -0.3f};
  q.seed = 11;
  q.approach.tau = tau_uniform(12);
  q.manipulation.tau = tau_uniform(10);
  return q;
}

struct Generated {
  std::shared_ptr<const ObjectShape> mug;
  GenerateRequest request;
  GeneratedMotion motion;
};

// One motion for the whole suite (generating it is most of the test's time).
const Generated& generated() {
  static const Generated g = [] {
    Generated out;
    out.mug = std::make_shared<ObjectShape>(builtin_object("mug"));
    out.request = mug_request(out.mug);
    auto cpu = make_cpu_backend();
    const Model model = load_model(kSourceDir + "/tests/fixtures/tiny_model.safetensors");
    const Generator generator(*cpu, model, procedural_body());
    out.motion = generator.generate(std::span(&out.request, 1))[0];
    return out;
  }();
  return g;
}

MotionExportInput input_for(const Generated& g, const GeneratedMotion* motion = nullptr) {
  MotionExportInput in;
  in.motion = motion != nullptr ? motion : &g.motion;
  in.body = &procedural_body();
  in.betas = g.request.betas;
  in.object = g.mug.get();
  in.name = "request_0";
  return in;
}

class ExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(generated().motion.error.empty()) << generated().motion.error;
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() / ("toho_export_test_" + std::to_string(::getpid()) + "_" + info->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  // A failed test, or TOHO_EXPORT_TEST_KEEP=1, leaves its files for a look.
  void TearDown() override {
    if (HasFailure() || std::getenv("TOHO_EXPORT_TEST_KEEP") != nullptr) {
      std::cout << "files kept in " << dir_.string() << "\n";
    } else {
      fs::remove_all(dir_);
    }
  }
  // Every file in the directory: a write leaves no temporary behind.
  std::vector<std::string> files() const {
    std::vector<std::string> out;
    for (const auto& e : fs::directory_iterator(dir_)) out.push_back(e.path().filename().string());
    std::sort(out.begin(), out.end());
    return out;
  }
  fs::path dir_;
};

std::vector<std::byte> read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::vector<char> chars((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::byte> out(chars.size());
  std::memcpy(out.data(), chars.data(), chars.size());
  return out;
}

uint32_t u32_at(const std::vector<std::byte>& bytes, size_t offset) {
  uint32_t v = 0;
  std::memcpy(&v, bytes.data() + offset, 4);
  return v;
}

// A .glb read back: its JSON and binary chunk, checked against the container rules.
struct Glb {
  json document;
  std::vector<std::byte> binary;

  explicit Glb(const fs::path& path) {
    const auto bytes = read_bytes(path);
    EXPECT_GE(bytes.size(), 28u);
    EXPECT_EQ(u32_at(bytes, 0), 0x46546C67u) << "magic";
    EXPECT_EQ(u32_at(bytes, 4), 2u) << "version";
    EXPECT_EQ(u32_at(bytes, 8), bytes.size()) << "length";
    const uint32_t json_length = u32_at(bytes, 12);
    EXPECT_EQ(u32_at(bytes, 16), 0x4E4F534Au) << "JSON chunk";
    EXPECT_EQ(json_length % 4, 0u);
    document = json::parse(std::string(reinterpret_cast<const char*>(bytes.data()) + 20, json_length));
    const size_t bin = 20 + json_length;
    const uint32_t bin_length = u32_at(bytes, bin);
    EXPECT_EQ(u32_at(bytes, bin + 4), 0x004E4942u) << "BIN chunk";
    EXPECT_EQ(bin_length % 4, 0u);
    EXPECT_EQ(bin + 8 + bin_length, bytes.size());
    binary.assign(bytes.begin() + static_cast<std::ptrdiff_t>(bin + 8), bytes.end());
  }

  template <class T>
  std::vector<T> accessor(uint32_t index) const {
    const json& a = document["accessors"][index];
    const json& view = document["bufferViews"][a["bufferView"].get<uint32_t>()];
    const std::map<std::string, size_t> components = {{"SCALAR", 1}, {"VEC3", 3}, {"VEC4", 4}, {"MAT4", 16}};
    const size_t count = a["count"].get<size_t>() * components.at(a["type"].get<std::string>());
    const size_t offset = view["byteOffset"].get<size_t>() + a.value("byteOffset", size_t{0});
    EXPECT_EQ(view["byteLength"].get<size_t>(), count * sizeof(T));
    EXPECT_EQ(offset % 4, 0u);
    std::vector<T> out(count);
    std::memcpy(out.data(), binary.data() + offset, count * sizeof(T));
    return out;
  }
  template <class T>
  std::vector<T> attribute(const char* name, uint32_t mesh = 0) const {
    return accessor<T>(document["meshes"][mesh]["primitives"][0]["attributes"][name].get<uint32_t>());
  }
  // The output of the animation channel that targets (node, path); empty if there is none.
  std::vector<float> channel(uint32_t node, const std::string& path) const {
    const json& animation = document["animations"][0];
    for (const json& c : animation["channels"]) {
      if (c["target"]["node"] == node && c["target"]["path"] == path) {
        return accessor<float>(animation["samplers"][c["sampler"].get<uint32_t>()]["output"].get<uint32_t>());
      }
    }
    return {};
  }
};

using Mat4 = std::array<double, 16>;  // row-major here

Mat4 trs(const float* t, const float* q) {
  const double x = q[0], y = q[1], z = q[2], w = q[3];
  // clang-format off
  return {1 - 2 * (y * y + z * z), 2 * (x * y - z * w),     2 * (x * z + y * w),     t[0],
          2 * (x * y + z * w),     1 - 2 * (x * x + z * z), 2 * (y * z - x * w),     t[1],
          2 * (x * z - y * w),     2 * (y * z + x * w),     1 - 2 * (x * x + y * y), t[2],
          0,                       0,                       0,                       1};
  // clang-format on
}

Mat4 multiply(const Mat4& a, const Mat4& b) {
  Mat4 c{};
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j < 4; ++j)
      for (int k = 0; k < 4; ++k) c[4 * i + j] += a[4 * i + k] * b[4 * k + j];
  return c;
}

TEST_F(ExportTest, GlbHoldsTheShapedSkinnedBodyAndTheObject) {
  const Generated& g = generated();
  const fs::path path = dir_ / "motion.glb";
  write_glb(path, input_for(g));
  EXPECT_EQ(files(), std::vector<std::string>{"motion.glb"});
  const Glb glb(path);
  const json& d = glb.document;
  EXPECT_EQ(d["asset"]["version"], "2.0");
  EXPECT_EQ(d["asset"]["generator"], "toho-vk");
  EXPECT_EQ(d["scenes"][0]["name"], "request_0");

  const BodyModel& body = procedural_body();
  const exports::ShapedBody shaped = exports::shape_body(body, g.request.betas);
  // 55 joints, then the body mesh node, then the object.
  ASSERT_EQ(d["nodes"].size(), kBodyJoints + 2);
  EXPECT_EQ(d["scenes"][0]["nodes"], json({kBodyJoints, 0, kBodyJoints + 1}));
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    const json& node = d["nodes"][j];
    EXPECT_EQ(node["name"], kSmplxJointNames[j]);
    EXPECT_FALSE(node.contains("rotation")) << "identity rest rotation";
    const int32_t parent = kSmplxParents[j];
    for (int k = 0; k < 3; ++k) {
      const float expected =
          parent < 0 ? shaped.joints[3 * j + k] : shaped.joints[3 * j + k] - shaped.joints[3 * parent + k];
      EXPECT_FLOAT_EQ(node["translation"][k].get<float>(), expected) << kSmplxJointNames[j];
    }
    if (parent >= 0) {
      const json& children = d["nodes"][parent]["children"];
      EXPECT_NE(std::find(children.begin(), children.end(), json(j)), children.end()) << kSmplxJointNames[j];
    }
  }
  const json& skin = d["skins"][0];
  EXPECT_EQ(skin["skeleton"], 0);
  EXPECT_EQ(skin["joints"].size(), kBodyJoints);
  const auto ibm = glb.accessor<float>(skin["inverseBindMatrices"].get<uint32_t>());
  ASSERT_EQ(ibm.size(), 16u * kBodyJoints);
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    for (int k = 0; k < 3; ++k) EXPECT_EQ(ibm[16 * j + 12 + k], -shaped.joints[3 * j + k]);  // column-major
    EXPECT_EQ(ibm[16 * j + 0], 1.0f);
    EXPECT_EQ(ibm[16 * j + 15], 1.0f);
  }

  // The bind pose is the shaped rest mesh; normals are unit; weights are the top 4, summing to 1.
  const json& body_node = d["nodes"][kBodyJoints];
  EXPECT_EQ(body_node["skin"], 0);
  EXPECT_FALSE(body_node.contains("translation"));
  const uint32_t body_mesh = body_node["mesh"].get<uint32_t>();
  EXPECT_EQ(glb.attribute<float>("POSITION", body_mesh), shaped.vertices);
  const auto normals = glb.attribute<float>("NORMAL", body_mesh);
  ASSERT_EQ(normals.size(), 3u * body.vertex_count);
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    const float* n = &normals[3 * v];
    ASSERT_NEAR(std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]), 1.0f, 1e-6f) << "vertex " << v;
  }
  const auto joints = glb.attribute<uint16_t>("JOINTS_0", body_mesh);
  const auto weights = glb.attribute<float>("WEIGHTS_0", body_mesh);
  ASSERT_EQ(weights.size(), 4u * body.vertex_count);
  double dropped_max = 0, dropped_sum = 0;
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    double sum = 0, kept = 0;
    for (int k = 0; k < 4; ++k) {
      const float w = weights[4 * v + k];
      sum += w;
      if (w == 0) {
        EXPECT_EQ(joints[4 * v + k], 0) << "vertex " << v;
      }
      if (w > 0) kept += body.skin_weights[uint64_t{v} * kBodyJoints + joints[4 * v + k]];
      if (k > 0) {
        EXPECT_LE(w, weights[4 * v]) << "the largest comes first";
      }
    }
    ASSERT_NEAR(sum, 1.0, 1e-6) << "vertex " << v;
    dropped_max = std::max(dropped_max, 1.0 - kept);
    dropped_sum += 1.0 - kept;
  }
  std::cout << "top-4 skin weights: the largest weight dropped at a vertex is " << dropped_max << ", the mean "
            << dropped_sum / body.vertex_count << "\n";
  const json& body_primitive = d["meshes"][body_mesh]["primitives"][0];
  EXPECT_EQ(glb.accessor<uint32_t>(body_primitive["indices"].get<uint32_t>()), body.faces);
  const json& position = d["accessors"][body_primitive["attributes"]["POSITION"].get<uint32_t>()];
  ASSERT_TRUE(position.contains("min") && position.contains("max"));

  // The object's own mesh and a material of its own.
  const json& object_node = d["nodes"][kBodyJoints + 1];
  EXPECT_EQ(object_node["name"], "mug");
  const uint32_t object_mesh = object_node["mesh"].get<uint32_t>();
  EXPECT_EQ(glb.attribute<float>("POSITION", object_mesh), g.mug->vertices);
  const json& object_primitive = d["meshes"][object_mesh]["primitives"][0];
  EXPECT_EQ(object_primitive["mode"], 4);
  EXPECT_NE(object_primitive["material"], body_primitive["material"]);
  EXPECT_NE(d["materials"][0]["pbrMetallicRoughness"]["baseColorFactor"],
            d["materials"][1]["pbrMetallicRoughness"]["baseColorFactor"]);
}

// Playing the animation back through the glTF node tree gives the generator's joints and object.
TEST_F(ExportTest, GlbAnimationReplaysTheGeneratedJointsAndObject) {
  const Generated& g = generated();
  const GeneratedMotion& m = g.motion;
  const fs::path path = dir_ / "motion.glb";
  write_glb(path, input_for(g));
  const Glb glb(path);
  const json& animation = glb.document["animations"][0];
  EXPECT_EQ(animation["name"], "request_0");
  EXPECT_EQ(animation["channels"].size(), kBodyJoints + 1 + 2);
  for (const json& s : animation["samplers"]) EXPECT_EQ(s["interpolation"], "LINEAR");
  const auto times = glb.accessor<float>(animation["samplers"][0]["input"].get<uint32_t>());
  EXPECT_EQ(times, m.time) << "the generator's times are already strictly increasing";

  std::vector<std::vector<float>> rotations(kBodyJoints);
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    rotations[j] = glb.channel(j, "rotation");
    ASSERT_EQ(rotations[j].size(), 4u * m.frames) << kSmplxJointNames[j];
  }
  const auto root_translation = glb.channel(0, "translation");
  ASSERT_EQ(root_translation.size(), 3u * m.frames);
  EXPECT_TRUE(glb.channel(1, "translation").empty()) << "only the root moves by translation";
  const auto object_translation = glb.channel(kBodyJoints + 1, "translation");
  const auto object_rotation = glb.channel(kBodyJoints + 1, "rotation");
  EXPECT_EQ(object_translation, m.object_translation);
  ASSERT_EQ(object_rotation.size(), 4u * m.frames);

  double worst_joint = 0, worst_object = 0;
  for (uint32_t f = 0; f < m.frames; ++f) {
    std::vector<Mat4> world(kBodyJoints);
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      const float* q = &rotations[j][4 * f];
      ASSERT_NEAR(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3], 1.0f, 1e-6f);
      if (f > 0) {
        const float* p = &rotations[j][4 * (f - 1)];
        EXPECT_GE(q[0] * p[0] + q[1] * p[1] + q[2] * p[2] + q[3] * p[3], 0.0f) << "same hemisphere";
      }
      std::vector<float> rest = glb.document["nodes"][j]["translation"].get<std::vector<float>>();
      const float* t = j == 0 ? &root_translation[3 * f] : rest.data();
      const Mat4 local = trs(t, q);
      world[j] = j == 0 ? local : multiply(world[kSmplxParents[j]], local);
      for (int k = 0; k < 3; ++k) {
        worst_joint = std::max(worst_joint, std::abs(world[j][4 * k + 3] - m.joints[(f * kBodyJoints + j) * 3 + k]));
      }
    }
    const Mat4 object = trs(&object_translation[3 * f], &object_rotation[4 * f]);
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) {
        worst_object = std::max(worst_object, std::abs(object[4 * r + c] - m.object_rotation[9 * f + 3 * r + c]));
      }
  }
  EXPECT_LT(worst_joint, 1e-4) << "metres";
  EXPECT_LT(worst_object, 1e-5);
}

TEST_F(ExportTest, RepeatedTimesAreNudgedAndStepsBackAreErrors) {
  const Generated& g = generated();
  GeneratedMotion m = g.motion;
  m.time[5] = m.time[4];
  m.time[6] = m.time[4];
  const auto times = strictly_increasing_times(m.time);
  EXPECT_EQ(times[4], m.time[4]);
  EXPECT_EQ(times[5], std::nextafter(m.time[4], INFINITY));
  EXPECT_EQ(times[6], std::nextafter(times[5], INFINITY));
  EXPECT_EQ(times[7], m.time[7]);
  const fs::path path = dir_ / "repeat.glb";
  write_glb(path, input_for(g, &m));
  const Glb glb(path);
  EXPECT_EQ(glb.accessor<float>(glb.document["animations"][0]["samplers"][0]["input"].get<uint32_t>()), times);
  EXPECT_EQ(glb.document["asset"]["extras"]["nudged_times"], 2);

  m.time[8] = m.time[3];
  const fs::path back = dir_ / "back.glb";
  try {
    write_glb(back, input_for(g, &m));
    FAIL() << "a time that goes back was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(back.string() + ": motion.time goes back at frame 8"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(back));
}

TEST_F(ExportTest, BadInputsAreErrorsNamingTheFileAndWriteNothing) {
  const Generated& g = generated();
  const fs::path path = dir_ / "bad.glb";
  auto expect_error = [&](const MotionExportInput& in, const std::string& what) {
    for (int kind = 0; kind < 3; ++kind) {
      try {
        if (kind == 0) write_glb(path, in);
        if (kind == 1) write_amass_npz(path, in, kFrameRate);
        if (kind == 2) write_motion_json(path, in, kFrameRate);
        ADD_FAILURE() << "accepted: " << what;
      } catch (const Error& e) {
        EXPECT_EQ(std::string(e.what()).rfind(path.string() + ": ", 0), 0u) << e.what();
        EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
      }
    }
    EXPECT_TRUE(files().empty());
  };
  MotionExportInput in = input_for(g);
  in.motion = nullptr;
  expect_error(in, "no motion");
  in = input_for(g);
  in.body = nullptr;
  expect_error(in, "no body model");

  GeneratedMotion failed;
  failed.error = "request 0: unknown task 'juggle'";
  expect_error(input_for(g, &failed), "the motion was not generated: request 0: unknown task 'juggle'");
  GeneratedMotion short_motion = g.motion;
  short_motion.joints.pop_back();
  expect_error(input_for(g, &short_motion), "motion.joints has");
  GeneratedMotion nan_motion = g.motion;
  nan_motion.translation[4] = std::nanf("");
  expect_error(input_for(g, &nan_motion), "motion.translation holds a non-finite value");
  in = input_for(g);
  in.betas[3] = INFINITY;
  expect_error(in, "betas hold a non-finite value");
  in = input_for(g);
  in.support = SupportBox{{0.0f, 0.0f, 1.0f}, {1.0f, 0.8f, 0.5f}};
  expect_error(in, "support is not a box");

  EXPECT_THROW(write_amass_npz(path, input_for(g), 0.0), Error);
  EXPECT_THROW(write_motion_json(path, input_for(g), kFrameRate, "{not json"), Error);
  EXPECT_TRUE(files().empty());
}

TEST_F(ExportTest, WritesReplaceAnExistingFileAtomically) {
  const Generated& g = generated();
  for (const char* name : {"m.glb", "m.npz", "m.json"}) {
    std::ofstream(dir_ / name) << "old contents";
  }
  write_glb(dir_ / "m.glb", input_for(g));
  write_amass_npz(dir_ / "m.npz", input_for(g), kFrameRate);
  write_motion_json(dir_ / "m.json", input_for(g), kFrameRate, R"({"task": "lift"})");
  EXPECT_EQ(files(), (std::vector<std::string>{"m.glb", "m.json", "m.npz"}));
  for (const char* name : {"m.glb", "m.npz", "m.json"}) EXPECT_GT(fs::file_size(dir_ / name), 1000u) << name;
}

// A point cloud object is drawn as POINTS; without an object there is no object node.
TEST_F(ExportTest, GlbWithAPointCloudOrNoObject) {
  const Generated& g = generated();
  const ObjectShape cloud = object_from_points("blob", {0.0f, 0.0f, 0.0f, 0.05f, 0.0f, 0.0f, 0.0f, 0.05f, 0.0f});
  MotionExportInput in = input_for(g);
  in.object = &cloud;
  write_glb(dir_ / "cloud.glb", in);
  const Glb with_cloud(dir_ / "cloud.glb");
  const json& primitive = with_cloud.document["meshes"][1]["primitives"][0];
  EXPECT_EQ(primitive["mode"], 0);
  EXPECT_FALSE(primitive.contains("indices"));
  EXPECT_EQ(with_cloud.attribute<float>("POSITION", 1), cloud.points);

  in.object = nullptr;
  write_glb(dir_ / "body.glb", in);
  const Glb body_only(dir_ / "body.glb");
  EXPECT_EQ(body_only.document["nodes"].size(), kBodyJoints + 1);
  EXPECT_EQ(body_only.document["animations"][0]["channels"].size(), kBodyJoints + 1);
  EXPECT_EQ(body_only.document["materials"].size(), 1u);
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// The support under an object that starts above the floor (scene_support.hpp): a static box
// node "support" whose top is the object's lowest point, with its own material; none on the floor.
TEST_F(ExportTest, GlbAndJsonHoldTheSupportUnderTheObject) {
  const Generated& g = generated();
  const Matrix3& rotation = g.request.object_rotation;
  const auto& translation = g.request.object_translation;
  const std::optional<SupportBox> support = support_under(*g.mug, rotation, translation);
  ASSERT_TRUE(support.has_value());
  // The mug's vertices at the start pose: the lowest and the xz extent.
  double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
  for (size_t v = 0; v < g.mug->vertex_count(); ++v) {
    for (int r = 0; r < 3; ++r) {
      double x = translation[r];
      for (int c = 0; c < 3; ++c) x += double{rotation[3 * r + c]} * g.mug->vertices[3 * v + c];
      lo[r] = std::min(lo[r], x), hi[r] = std::max(hi[r], x);
    }
  }
  const double lowest = lo[1];
  EXPECT_EQ(support->min[1], 0.0f);
  EXPECT_NEAR(support->max[1], lowest, 1e-6);
  for (const int axis : {0, 2}) {
    const double side = support->max[axis] - support->min[axis];
    EXPECT_NEAR(side, std::max(hi[axis] - lo[axis] + 2 * kSupportMargin, double{kSupportMinSide}), 1e-5) << axis;
    EXPECT_NEAR(0.5 * (support->max[axis] + support->min[axis]), 0.5 * (hi[axis] + lo[axis]), 1e-6) << axis;
  }

  MotionExportInput in = input_for(g);
  in.support = support;
  write_glb(dir_ / "support.glb", in);
  const Glb glb(dir_ / "support.glb");
  const json& d = glb.document;
  ASSERT_EQ(d["nodes"].size(), kBodyJoints + 3);
  const json& node = d["nodes"][kBodyJoints + 2];
  EXPECT_EQ(node["name"], "support");
  EXPECT_EQ(d["scenes"][0]["nodes"], json({kBodyJoints, 0, kBodyJoints + 1, kBodyJoints + 2}));
  const std::vector<float> origin = node["translation"].get<std::vector<float>>();
  const uint32_t mesh = node["mesh"].get<uint32_t>();
  const json& position = d["accessors"][d["meshes"][mesh]["primitives"][0]["attributes"]["POSITION"].get<uint32_t>()];
  for (int axis = 0; axis < 3; ++axis) {
    EXPECT_NEAR(origin[axis] + position["min"][axis].get<float>(), support->min[axis], 1e-6) << axis;
    EXPECT_NEAR(origin[axis] + position["max"][axis].get<float>(), support->max[axis], 1e-6) << axis;
  }
  EXPECT_EQ(origin[1] + position["max"][1].get<float>(), support->max[1]) << "the top is the object's lowest point";
  EXPECT_EQ(glb.attribute<float>("POSITION", mesh).size(), 24u * 3);
  EXPECT_TRUE(glb.channel(kBodyJoints + 2, "translation").empty()) << "the support does not move";
  const json& materials = d["materials"];
  const uint32_t material = d["meshes"][mesh]["primitives"][0]["material"].get<uint32_t>();
  EXPECT_EQ(materials[material]["name"], "support");
  for (uint32_t other = 0; other < material; ++other) {
    EXPECT_NE(materials[other]["pbrMetallicRoughness"]["baseColorFactor"],
              materials[material]["pbrMetallicRoughness"]["baseColorFactor"]);
  }

  write_motion_json(dir_ / "support.json", in, kFrameRate);
  const json j = json::parse(read_text(dir_ / "support.json"));
  EXPECT_EQ(j["support"].size(), 2u);
  EXPECT_EQ(j["support"]["min"].get<std::vector<float>>(),
            std::vector<float>(support->min.begin(), support->min.end()));
  EXPECT_EQ(j["support"]["max"].get<std::vector<float>>(),
            std::vector<float>(support->max.begin(), support->max.end()));
  write_motion_json(dir_ / "none.json", input_for(g), kFrameRate);
  EXPECT_FALSE(json::parse(read_text(dir_ / "none.json")).contains("support"));

  // On the floor (its lowest point under 2 cm up): no support.
  std::array<float, 3> low = translation;
  low[1] = static_cast<float>(translation[1] - lowest + 0.019);
  EXPECT_FALSE(support_under(*g.mug, rotation, low).has_value());
  low[1] = static_cast<float>(translation[1] - lowest + 0.021);
  EXPECT_TRUE(support_under(*g.mug, rotation, low).has_value());
}

// The Khronos glTF-Validator, as installed by scripts/install-gltf-validator.sh (ctest's
// export.gltf_validator runs the install, then this test with TOHO_REQUIRE_GLTF_VALIDATOR=1).
TEST_F(ExportTest, KhronosValidatorFindsNoErrorsOrWarnings) {
  const fs::path validator = fs::path(kSourceDir) / "tools/gltf-validator/node_modules/gltf-validator/package.json";
  if (!fs::exists(validator)) {
    if (std::getenv("TOHO_REQUIRE_GLTF_VALIDATOR") != nullptr) FAIL() << "no validator at " << validator;
    GTEST_SKIP() << "the glTF validator is not installed (scripts/install-gltf-validator.sh)";
  }
  const Generated& g = generated();
  const ObjectShape cloud = object_from_points("blob", {0.0f, 0.0f, 0.0f, 0.05f, 0.0f, 0.0f, 0.0f, 0.05f, 0.0f});
  MotionExportInput in = input_for(g);
  in.support = support_under(*g.mug, g.request.object_rotation, g.request.object_translation);
  ASSERT_TRUE(in.support.has_value());
  write_glb(dir_ / "mug.glb", in);
  in.support.reset();
  in.object = &cloud;
  write_glb(dir_ / "cloud.glb", in);
  in.object = nullptr;
  write_glb(dir_ / "body.glb", in);

  const fs::path report = dir_ / "report.txt";
  const std::string command = "node " + kSourceDir + "/tests/export/validate_gltf.js --max-warnings 0 " +
                              (dir_ / "mug.glb").string() + " " + (dir_ / "cloud.glb").string() + " " +
                              (dir_ / "body.glb").string() + " > " + report.string() + " 2>&1";
  const int status = std::system(command.c_str());
  const std::string output = read_text(report);
  std::cout << output;
  EXPECT_EQ(status, 0) << output;
  EXPECT_NE(output.find("mug.glb: validator"), std::string::npos) << output;
}

TEST_F(ExportTest, AmassNpzHasTheDocumentedKeys) {
  const Generated& g = generated();
  const GeneratedMotion& m = g.motion;
  const fs::path path = dir_ / "motion.npz";
  write_amass_npz(path, input_for(g), kFrameRate);
  EXPECT_EQ(files(), std::vector<std::string>{"motion.npz"});

  NpzReader npz = NpzReader::open(path);
  const NpyArray poses = npz.read("poses");
  EXPECT_EQ(poses.header.descr, "<f4");
  EXPECT_EQ(poses.header.shape, (std::vector<uint64_t>{m.frames, 165}));
  EXPECT_EQ(npy_to_float(poses, "poses"), m.axis_angle);
  EXPECT_EQ(npy_to_float(npz.read("trans"), "trans"), m.translation);
  EXPECT_EQ(npy_to_float(npz.read("betas"), "betas"),
            std::vector<float>(g.request.betas.begin(), g.request.betas.end()));
  EXPECT_EQ(npy_to_double(npz.read("mocap_frame_rate"), "rate"), std::vector<double>{kFrameRate});
  EXPECT_EQ(npz.header("gender").type, NpyType::unicode);
  EXPECT_EQ(npy_to_int64(npz.read("segment"), "segment"), std::vector<int64_t>(m.segment.begin(), m.segment.end()));
  const auto orient = npy_to_float(npz.read("object_orient"), "object_orient");
  for (uint32_t f = 0; f < m.frames; ++f) {
    const Matrix3 r = rotation_from_axis_angle({orient[3 * f], orient[3 * f + 1], orient[3 * f + 2]});
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(r[k], m.object_rotation[9 * f + k], 1e-5f) << "frame " << f;
  }

  // numpy, without allow_pickle: every key, dtype and shape (tests/export/check_amass_npz.py).
  const uint64_t contacts = m.contacts.size() / m.frames;
  const fs::path report = dir_ / "numpy.txt";
  const std::string command = "/usr/bin/python3 " + kSourceDir + "/tests/export/check_amass_npz.py " + path.string() +
                              " " + std::to_string(m.frames) + " " + std::to_string(kFrameRate) +
                              (contacts ? " --contacts " + std::to_string(contacts) : "") + " --object mug > " +
                              report.string() + " 2>&1";
  const int status = std::system(command.c_str());
  std::cout << read_text(report);
  EXPECT_EQ(status, 0) << read_text(report);
}

// The npz's source_* keys (toho upsample): what read_motion_source gives back is the request's
// input to stages 3 and 4, exactly; a file without them, or with a bad one, is refused by key.
TEST_F(ExportTest, AmassNpzSourceReadsBackAsTheRequest) {
  const Generated& g = generated();
  const fs::path path = dir_ / "motion.npz";
  MotionExportInput in = input_for(g);
  in.model = {"tiny_model.safetensors", false, "test", "0123456789abcdef"};
  in.source = {&g.request, R"({"object": "mug"})"};
  write_amass_npz(path, in, kFrameRate);
  const MotionSourceFile s = read_motion_source(path);
  EXPECT_EQ(s.model_name, "tiny_model.safetensors");
  EXPECT_EQ(s.model_fingerprint, "0123456789abcdef");
  EXPECT_EQ(s.body_name, "procedural");
  EXPECT_EQ(s.request_json, R"({"object": "mug"})");
  EXPECT_EQ(s.frame_rate, kFrameRate);
  EXPECT_EQ(s.frames, g.motion.frames);
  const GenerateRequest& q = s.request;
  EXPECT_EQ(q.task, g.request.task);
  EXPECT_EQ(q.betas, g.request.betas);
  EXPECT_EQ(q.start_pose, g.request.start_pose);
  EXPECT_EQ(q.start_translation, g.request.start_translation);
  EXPECT_EQ(q.object_rotation, g.request.object_rotation);
  EXPECT_EQ(q.object_translation, g.request.object_translation);
  EXPECT_EQ(q.approach.duration_seconds, g.request.approach.duration_seconds);
  EXPECT_EQ(q.manipulation.duration_seconds, g.request.manipulation.duration_seconds);
  ASSERT_TRUE(q.keyframes.has_value());
  EXPECT_EQ(q.keyframes->sampler_output, g.motion.keyframes.sampler_output);
  EXPECT_EQ(q.keyframes->goal_output, g.motion.keyframes.goal_output);
  EXPECT_EQ(q.object, nullptr);
  // Each segment's τ, the manipulation's shared touch frame put back.
  EXPECT_EQ(s.tau[0], g.request.approach.tau);
  EXPECT_EQ(s.tau[1], g.request.manipulation.tau);

  // Twice the frame rate: the uniform grid's every point kept; another rate: its own grid.
  EXPECT_EQ(resampled_tau(s.tau[0], kFrameRate, 1.0, 2 * kFrameRate), tau_uniform(23));
  EXPECT_EQ(resampled_tau(s.tau[0], kFrameRate, 1.0, 1.5 * kFrameRate), tau_from_duration(1.0, 1.5 * kFrameRate));
  const std::vector<float> uneven = {0.0f, 0.3f, 1.0f};
  EXPECT_EQ(resampled_tau(uneven, kFrameRate, 2.0, 2 * kFrameRate), tau_from_duration(2.0, 2 * kFrameRate));
  expect_error_containing([&] { resampled_tau(s.tau[0], kFrameRate, 1.0, 0.0); }, "fps must be finite and > 0");

  // Without a source: refused, naming the key and how to make one.
  const fs::path plain = dir_ / "plain.npz";
  write_amass_npz(plain, input_for(g), kFrameRate);
  expect_error_containing([&] { read_motion_source(plain); }, "plain.npz: source_version is missing");
  // A source without keyframes or a fingerprint is not written.
  MotionExportInput no_print = in;
  no_print.model.fingerprint.clear();
  expect_error_containing([&] { write_amass_npz(dir_ / "x.npz", no_print, kFrameRate); }, "model's fingerprint");
  GeneratedMotion bare = g.motion;
  bare.keyframes = {};
  MotionExportInput no_keys = in;
  no_keys.motion = &bare;
  expect_error_containing([&] { write_amass_npz(dir_ / "x.npz", no_keys, kFrameRate); }, "motion's keyframes");
  EXPECT_FALSE(fs::exists(dir_ / "x.npz"));
}

TEST_F(ExportTest, MotionJsonHoldsEveryFrameAndTheRequest) {
  const Generated& g = generated();
  const GeneratedMotion& m = g.motion;
  const fs::path path = dir_ / "motion.json";
  write_motion_json(path, input_for(g), kFrameRate, R"({"task": "lift", "seed": 11})");
  const json d = json::parse(read_text(path));
  EXPECT_EQ(d["format"], "toho-motion");
  EXPECT_EQ(d["request"], json({{"task", "lift"}, {"seed", 11}}));
  EXPECT_EQ(d["frames"], m.frames);
  EXPECT_EQ(d["fps"], kFrameRate);
  EXPECT_EQ(d["joint_names"].size(), kBodyJoints);
  EXPECT_EQ(d["joint_names"][21], "right_wrist");
  EXPECT_EQ(d["object"]["name"], "mug");
  const json& data = d["frames_data"];
  for (const char* field :
       {"time", "tau", "segment", "translation", "axis_angle", "joints", "object_translation", "object_rotation"}) {
    ASSERT_EQ(data[field].size(), m.frames) << field;
  }
  EXPECT_EQ(data["axis_angle"][0].size(), kBodyJoints);
  EXPECT_EQ(data["object_rotation"][0].size(), 3u);
  // Numbers are the shortest decimals that read back as the same floats.
  for (uint32_t f = 0; f < m.frames; ++f) {
    EXPECT_EQ(data["time"][f].get<float>(), m.time[f]);
    EXPECT_EQ(data["segment"][f].get<int>(), m.segment[f]);
    for (uint32_t j = 0; j < kBodyJoints; ++j)
      for (int k = 0; k < 3; ++k) {
        ASSERT_EQ(data["joints"][f][j][k].get<float>(), m.joints[(f * kBodyJoints + j) * 3 + k]);
        ASSERT_EQ(data["axis_angle"][f][j][k].get<float>(), m.axis_angle[(f * kBodyJoints + j) * 3 + k]);
      }
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        ASSERT_EQ(data["object_rotation"][f][r][c].get<float>(), m.object_rotation[9 * f + 3 * r + c]);
  }
  if (!m.contacts.empty()) {
    EXPECT_EQ(data["contacts"].size(), m.frames);
    EXPECT_EQ(d["contact_names"][0], "left_heel");
  }
  // The generator's warnings for the request, as they are.
  EXPECT_EQ(d["warnings"], json(m.warnings));
  GeneratedMotion warned = m;
  warned.warnings = {"request 0: object_distance 10.00 m is outside the model's envelope [0.40, 4.00] m"};
  write_motion_json(path, input_for(g, &warned), kFrameRate);
  EXPECT_EQ(json::parse(read_text(path))["warnings"], json(warned.warnings));
  // Without a request, "request" is null; without a model name, "model" is.
  EXPECT_TRUE(d["model"].is_null());
  write_motion_json(path, input_for(g), kFrameRate);
  EXPECT_TRUE(json::parse(read_text(path))["request"].is_null());
  // The model that ran, as the caller names it.
  MotionExportInput named = input_for(g);
  named.model = {"toho-demo-procedural.safetensors", true, "trained: test"};
  write_motion_json(path, named, kFrameRate);
  EXPECT_EQ(json::parse(read_text(path))["model"],
            json({{"name", "toho-demo-procedural.safetensors"}, {"embedded", true}, {"provenance", "trained: test"}}));
}

}  // namespace
}  // namespace toho::testing
