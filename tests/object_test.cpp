// Objects (docs/OBJECTS.md): OBJ and PLY files through assimp, point clouds, area-weighted
// surface sampling, the built-in objects, and the hostile corpus of tests/hostile/objects/
// (made by make_hostile_objects.py) with the message each file must give.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "runtime/object/object_checks.hpp"
#include "runtime/object/surface_sampling.hpp"
#include "tests/expect_error.hpp"
#include "toho/error.hpp"
#include "toho/object.hpp"

namespace toho {
namespace {

using testing::expect_error_containing;

const std::string kObjectDir = std::string(TOHO_SOURCE_DIR) + "/tests/hostile/objects/";

// Ericson, Real-Time Collision Detection 5.1.5: the closest point of triangle abc to p.
double distance_to_triangle(const double p[3], const double a[3], const double b[3], const double c[3]) {
  const auto sub = [](const double* u, const double* v, double* out) {
    for (int k = 0; k < 3; ++k) out[k] = u[k] - v[k];
  };
  const auto dot = [](const double* u, const double* v) { return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]; };
  double ab[3], ac[3], ap[3], bp[3], cp[3], closest[3];
  sub(b, a, ab), sub(c, a, ac), sub(p, a, ap);
  const auto at = [&](double v, double w) {
    for (int k = 0; k < 3; ++k) closest[k] = a[k] + v * ab[k] + w * ac[k];
  };
  const double d1 = dot(ab, ap), d2 = dot(ac, ap);
  sub(p, b, bp);
  const double d3 = dot(ab, bp), d4 = dot(ac, bp);
  sub(p, c, cp);
  const double d5 = dot(ab, cp), d6 = dot(ac, cp);
  const double va = d3 * d6 - d5 * d4, vb = d5 * d2 - d1 * d6, vc = d1 * d4 - d3 * d2;
  if (d1 <= 0 && d2 <= 0)
    at(0, 0);
  else if (d3 >= 0 && d4 <= d3)
    at(1, 0);
  else if (d6 >= 0 && d5 <= d6)
    at(0, 1);
  else if (vc <= 0 && d1 >= 0 && d3 <= 0)
    at(d1 / (d1 - d3), 0);
  else if (vb <= 0 && d2 >= 0 && d6 <= 0)
    at(0, d2 / (d2 - d6));
  else if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0) {
    const double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    at(1 - w, w);
  } else {
    const double denominator = 1 / (va + vb + vc);
    at(vb * denominator, vc * denominator);
  }
  double offset[3];
  sub(p, closest, offset);
  return std::sqrt(dot(offset, offset));
}

double max_distance_to_surface(const ObjectShape& shape) {
  double worst = 0;
  for (size_t i = 0; i < shape.point_count(); ++i) {
    const double p[3] = {shape.points[3 * i], shape.points[3 * i + 1], shape.points[3 * i + 2]};
    double nearest = INFINITY;
    for (size_t t = 0; t < shape.triangle_count(); ++t) {
      double corner[3][3];
      for (int k = 0; k < 3; ++k)
        for (int d = 0; d < 3; ++d)
          corner[k][d] = shape.vertices[3 * size_t(shape.triangles[3 * t + size_t(k)]) + size_t(d)];
      nearest = std::min(nearest, distance_to_triangle(p, corner[0], corner[1], corner[2]));
    }
    worst = std::max(worst, nearest);
  }
  return worst;
}

struct Box {
  double low[3] = {INFINITY, INFINITY, INFINITY}, high[3] = {-INFINITY, -INFINITY, -INFINITY};
};
Box bounds(const std::vector<float>& coordinates) {
  Box box;
  for (size_t i = 0; i < coordinates.size(); ++i) {
    box.low[i % 3] = std::min(box.low[i % 3], double(coordinates[i]));
    box.high[i % 3] = std::max(box.high[i % 3], double(coordinates[i]));
  }
  return box;
}

bool same_bits(const std::vector<float>& a, const std::vector<float>& b) {
  return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
}

bool any_warning_contains(const ObjectShape& shape, const std::string& fragment) {
  return std::any_of(shape.warnings.begin(), shape.warnings.end(),
                     [&](const std::string& w) { return w.find(fragment) != std::string::npos; });
}

// ---- valid files ----

struct ValidFile {
  const char* file;
  size_t vertices, triangles, points;
  double area;  // 0: a point cloud
};

class ValidObjectFile : public ::testing::TestWithParam<ValidFile> {};

TEST_P(ValidObjectFile, LoadsWithTheExpectedCounts) {
  const ValidFile& expected = GetParam();
  const ObjectShape shape = load_object(kObjectDir + expected.file);
  EXPECT_EQ(shape.name, std::filesystem::path(expected.file).stem().string());
  EXPECT_EQ(shape.vertex_count(), expected.vertices);
  EXPECT_EQ(shape.triangle_count(), expected.triangles);
  EXPECT_EQ(shape.point_count(), expected.points);
  EXPECT_EQ(shape.is_point_cloud(), expected.triangles == 0);
  if (expected.area > 0) {
    EXPECT_NEAR(object::surface_area(shape.vertices, shape.triangles), expected.area, 1e-6 * expected.area);
    EXPECT_LT(max_distance_to_surface(shape), 1e-6);
  }
  EXPECT_FLOAT_EQ(shape.radius, object::max_distance_from_origin(shape.points));
}

INSTANTIATE_TEST_SUITE_P(
    Files, ValidObjectFile,
    ::testing::Values(ValidFile{"valid_cube_quads.obj", 8, 12, 2048, 0.06},  // quads with vn/vt: welded to 8
                      ValidFile{"valid_cube_quads_big_endian.ply", 8, 12, 2048, 0.06},
                      ValidFile{"valid_two_triangles.obj", 6, 2, 2048, 0.01},
                      ValidFile{"valid_tetra_ascii.ply", 4, 4, 2048, 0.015 + 0.005 * std::sqrt(3.0)},
                      ValidFile{"valid_tetra_binary.ply", 4, 4, 2048, 0.015 + 0.005 * std::sqrt(3.0)},
                      ValidFile{"valid_tetra_crlf.ply", 4, 4, 2048, 0.015 + 0.005 * std::sqrt(3.0)},
                      ValidFile{"valid_triangle_and_line.obj", 4, 1, 2048, 0.005},
                      ValidFile{"valid_points.ply", 0, 0, 100, 0}, ValidFile{"valid_points_double.ply", 0, 0, 50, 0},
                      ValidFile{"valid_points.obj", 0, 0, 30, 0}, ValidFile{"valid_lines_only.obj", 0, 0, 3, 0}),
    [](const auto& test_info) {
      std::string name = test_info.param.file;
      std::replace(name.begin(), name.end(), '.', '_');
      return name;
    });

TEST(ObjectFile, QuadCubeIsClosedAndOutwardInBothFormats) {
  for (const char* file : {"valid_cube_quads.obj", "valid_cube_quads_big_endian.ply"}) {
    const ObjectShape cube = load_object(kObjectDir + file);
    EXPECT_TRUE(object::edge_report(cube.triangles).closed_and_oriented()) << file;
    EXPECT_NEAR(object::signed_volume(cube.vertices, cube.triangles), 0.001, 1e-9) << file;
    EXPECT_TRUE(cube.warnings.empty()) << file;
  }
}

TEST(ObjectFile, AsciiAndBinaryPlyGiveTheSameObject) {
  const ObjectShape ascii = load_object(kObjectDir + "valid_tetra_ascii.ply");
  const ObjectShape binary = load_object(kObjectDir + "valid_tetra_binary.ply");
  EXPECT_TRUE(same_bits(ascii.vertices, binary.vertices));
  EXPECT_EQ(ascii.triangles, binary.triangles);
  EXPECT_TRUE(same_bits(ascii.points, binary.points));
  EXPECT_GT(object::signed_volume(ascii.vertices, ascii.triangles), 0);
}

TEST(ObjectFile, PointCloudKeepsTheFilePointsInOrder) {
  const ObjectShape cloud = load_object(kObjectDir + "valid_points.ply", {.sample_count = 7});  // not resampled
  ASSERT_EQ(cloud.point_count(), 100u);
  EXPECT_TRUE(cloud.vertices.empty());
  EXPECT_FLOAT_EQ(cloud.points[0], -0.0f);
  EXPECT_FLOAT_EQ(cloud.points[4], -0.049f);
  EXPECT_FLOAT_EQ(cloud.points[5], 0.04f);
}

TEST(ObjectFile, IgnoredPrimitivesAreWarnedAbout) {
  EXPECT_TRUE(any_warning_contains(load_object(kObjectDir + "valid_triangle_and_line.obj"),
                                   "its 1 line and 0 point primitives are not surface and were ignored"));
  EXPECT_TRUE(any_warning_contains(load_object(kObjectDir + "valid_lines_only.obj"),
                                   "has 2 lines and 0 point primitives and no triangles; it is read as a point cloud"));
}

TEST(ObjectFile, ScaleMultipliesEveryCoordinate) {
  const ObjectShape metres = load_object(kObjectDir + "valid_tetra_binary.ply");
  const ObjectShape scaled = load_object(kObjectDir + "valid_tetra_binary.ply", {.scale = 2.0f});
  for (size_t i = 0; i < metres.vertices.size(); ++i) EXPECT_EQ(scaled.vertices[i], 2 * metres.vertices[i]);
  EXPECT_FLOAT_EQ(scaled.radius, 2 * metres.radius);
  const ObjectShape cloud = load_object(kObjectDir + "valid_points.obj", {.scale = 0.5f});
  EXPECT_FLOAT_EQ(cloud.radius, 0.5f * load_object(kObjectDir + "valid_points.obj").radius);
}

TEST(ObjectFile, OneMetreObjectIsWarnedAbout) {
  const ObjectShape cube = load_object(kObjectDir + "valid_one_metre_cube.obj");
  ASSERT_EQ(cube.warnings.size(), 1u);
  const std::string& warning = cube.warnings[0];
  EXPECT_EQ(warning.rfind("object 'valid_one_metre_cube' reaches 0.", 0), 0u) << warning;
  EXPECT_NE(
      warning.find(" m from its origin; the BPS basis covers 0.15 m, so its far parts are not seen by the goal net"),
      std::string::npos)
      << warning;
  EXPECT_GT(cube.radius, 0.7f);
  EXPECT_LE(cube.radius, 0.8661f);
}

// ---- the hostile corpus ----

std::vector<std::pair<std::string, std::string>> hostile_cases() {
  std::ifstream in(kObjectDir + "cases.json");
  const nlohmann::json table = nlohmann::json::parse(in);
  std::vector<std::pair<std::string, std::string>> cases;
  for (const auto& [file, message] : table.items()) cases.emplace_back(file, message.get<std::string>());
  return cases;
}

class HostileObjectFile : public ::testing::TestWithParam<std::pair<std::string, std::string>> {};

TEST_P(HostileObjectFile, GivesOneClearError) {
  const auto& [file, expected] = GetParam();
  const std::string path = kObjectDir + file;
  try {
    load_object(path);
    FAIL() << path << " loaded without an error";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(expected), std::string::npos) << "message: " << message;
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << "the message should start with the file: " << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
  }
}

INSTANTIATE_TEST_SUITE_P(Corpus, HostileObjectFile, ::testing::ValuesIn(hostile_cases()), [](const auto& test_info) {
  std::string name = test_info.param.first;
  std::replace(name.begin(), name.end(), '.', '_');
  return name;
});

TEST(HostileObjectFile, CorpusCoversEveryCheck) { EXPECT_GE(hostile_cases().size(), 25u); }

TEST(HostileObjectFile, MissingFileNamesThePath) {
  expect_error_containing([] { load_object("/nonexistent/mug.obj"); },
                          "/nonexistent/mug.obj: cannot open: no such file");
}

TEST(HostileObjectFile, DirectoryIsNotAnObject) {
  const std::filesystem::path directory = std::filesystem::path(::testing::TempDir()) / "a_folder.obj";
  std::filesystem::create_directories(directory);
  expect_error_containing([&] { load_object(directory); }, "a_folder.obj: is a directory, not an object file");
}

TEST(HostileObjectFile, ExtensionIsCaseInsensitive) {
  const std::filesystem::path copy = std::filesystem::path(::testing::TempDir()) / "CUBE.OBJ";
  std::filesystem::copy_file(kObjectDir + "valid_cube_quads.obj", copy,
                             std::filesystem::copy_options::overwrite_existing);
  EXPECT_EQ(load_object(copy).triangle_count(), 12u);
}

TEST(HostileObjectFile, BadOptionsAreNamed) {
  const std::string cube = kObjectDir + "valid_cube_quads.obj";
  expect_error_containing([&] { load_object(cube, {.sample_count = 0}); },
                          "ObjectLoadOptions::sample_count must be in 1..16777216, not 0");
  expect_error_containing([&] { load_object(cube, {.scale = -1}); },
                          "ObjectLoadOptions::scale must be a positive finite number");
  expect_error_containing([&] { load_object(cube, {.scale = NAN}); },
                          "ObjectLoadOptions::scale must be a positive finite number");
  // Finite in the file, infinite once scaled.
  const std::filesystem::path large = std::filesystem::path(::testing::TempDir()) / "large.obj";
  std::ofstream(large) << "v 0 0 0\nv 1e30 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_EQ(load_object(large).vertex_count(), 3u);
  expect_error_containing([&] { load_object(large, {.scale = 1e10f}); },
                          "vertex 1 is (inf, 0, 0); every coordinate must be finite");
}

// ---- objects from memory ----

TEST(ObjectFromMemory, PointsAreValidated) {
  expect_error_containing([] { object_from_points("cloud", {}); },
                          "object 'cloud': has no points; an object needs at least 1");
  expect_error_containing(
      [] {
        object_from_points("cloud", {1, 2});
      },
      "object 'cloud': 2 coordinates is not a whole number of points");
  expect_error_containing(
      [] {
        object_from_points("cloud", {0, 0, 0, 1, NAN, 0});
      },
      "object 'cloud': point 1 is (1, nan, 0); every coordinate must be finite");
  const ObjectShape one = object_from_points("one", {0.03f, 0.04f, 0});
  EXPECT_FLOAT_EQ(one.radius, 0.05f);
  EXPECT_TRUE(one.warnings.empty());
  EXPECT_TRUE(one.is_point_cloud());
}

TEST(ObjectFromMemory, MeshIsValidated) {
  const std::vector<float> triangle = {0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0};
  expect_error_containing(
      [&] {
        object_from_mesh("m", triangle, {0, 1, 5});
      },
      "object 'm': triangle 0 uses vertex 5, but there are 3 vertices");
  expect_error_containing([&] { object_from_mesh("m", triangle, {}); }, "object 'm': has no triangles");
  expect_error_containing(
      [&] {
        object_from_mesh("m", triangle, {0, 1});
      },
      "2 triangle indices is not a whole number of triangles");
  expect_error_containing([&] { object_from_mesh("m", {}, {0, 1, 2}); }, "object 'm': has no vertices");
  expect_error_containing(
      [&] {
        object_from_mesh("m", triangle, {0, 1, 1, 2, 2, 2});
      },
      "its 2 triangles have zero total area");
  expect_error_containing(
      [&] {
        object_from_mesh("m", {0, 0, INFINITY, 1, 0, 0, 0, 1, 0}, {0, 1, 2});
      },
      "object 'm': vertex 0 is (0, 0, inf)");
}

TEST(ObjectFromMemory, PointsAreNotRecentred) {
  // A 10 cm triangle 1 m along x: the samples stay there, and both warnings say so.
  const ObjectShape far = object_from_mesh("far", {1, 0, 0, 1.1f, 0, 0, 1, 0.1f, 0}, {0, 1, 2});
  EXPECT_GE(bounds(far.points).low[0], 1.0);
  EXPECT_EQ(far.warnings.size(), 2u);
  EXPECT_TRUE(any_warning_contains(far, "object 'far' reaches 1.10 m from its origin"));
  EXPECT_TRUE(any_warning_contains(far, "object 'far' has its centroid 1.0"));
  EXPECT_TRUE(any_warning_contains(object_from_points("offset", {0.2f, 0, 0, 0.25f, 0, 0}),
                                   "has its centroid 0.23 m from its origin"));
}

// ---- sampling ----

TEST(SurfaceSampling, SplitMix64MatchesTheReference) {
  // The first outputs for seed 1234567 of Vigna's splitmix64.c.
  object::SplitMix64 random(1234567);
  EXPECT_EQ(random.next(), 6457827717110365317ull);
  EXPECT_EQ(random.next(), 3203168211198807973ull);
  EXPECT_EQ(random.next(), 9817491932198370423ull);
  EXPECT_EQ(random.next(), 4593380528125082431ull);
  EXPECT_EQ(random.next(), 16408922859458223821ull);
}

TEST(SurfaceSampling, SameSeedSameBitsOtherSeedOtherPoints) {
  const std::string file = kObjectDir + "valid_cube_quads.obj";
  const ObjectShape a = load_object(file, {.seed = 5});
  const ObjectShape b = load_object(file, {.seed = 5});
  const ObjectShape c = load_object(file, {.seed = 6});
  EXPECT_TRUE(same_bits(a.points, b.points));
  ASSERT_EQ(a.points.size(), c.points.size());
  size_t equal = 0;
  for (size_t i = 0; i < a.points.size(); ++i) equal += a.points[i] == c.points[i];
  EXPECT_LT(equal, a.points.size() / 10);  // only a point on a cube edge can repeat a coordinate
}

TEST(SurfaceSampling, PinnedBitsForOneSeed) {
  // The same numbers on every machine and compiler: SplitMix64, doubles, no FMA, IEEE sqrt.
  const std::vector<float> vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::vector<float> points = sample_surface_points(vertices, std::vector<uint32_t>{0, 1, 2, 0, 1, 3}, 2, 42);
  const std::vector<float> expected = {0x1.2766f8p-2f, 0, 0x1.c8550ep-4f, 0x1.a5062cp-6f, 0x1.5ac256p-3f, 0};
  EXPECT_TRUE(same_bits(points, expected))
      << points[0] << " " << points[1] << " " << points[2] << " " << points[3] << " " << points[4] << " " << points[5];
}

TEST(SurfaceSampling, FollowsTheArea) {
  // Triangles of area 1 : 3 (x < 0 is the small one). 100000 samples: the count of the small
  // one has a standard deviation of 0.14 %, so +-1 % is over 7 of them, and the seed is fixed.
  const ObjectShape shape = load_object(kObjectDir + "valid_two_triangles.obj", {.sample_count = 100000, .seed = 7});
  size_t small = 0;
  for (size_t i = 0; i < shape.point_count(); ++i) small += shape.points[3 * i] < 0;
  EXPECT_NEAR(double(small) / double(shape.point_count()), 0.25, 0.01);
}

TEST(SurfaceSampling, ZeroAreaTrianglesAreNeverPicked) {
  // A degenerate triangle first and last, a real one in the middle, all in the plane z = 0
  // except the degenerate ones' z = 1.
  const std::vector<float> vertices = {0, 0, 1, 1, 0, 1, 2, 0, 1, 0, 0, 0, 0.1f, 0, 0, 0, 0.1f, 0};
  const std::vector<float> points =
      sample_surface_points(vertices, std::vector<uint32_t>{0, 1, 2, 3, 4, 5, 2, 1, 0}, 5000, 3);
  for (size_t i = 0; i < points.size(); i += 3) ASSERT_EQ(points[i + 2], 0.0f) << "sample " << i / 3;
}

TEST(SurfaceSampling, FillsTheTriangleUniformly) {
  // In the unit right triangle, the share of samples with x + y < 1/2 is the area share, 1/4.
  const std::vector<float> vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const std::vector<float> points = sample_surface_points(vertices, std::vector<uint32_t>{0, 1, 2}, 100000, 11);
  size_t near_corner = 0;
  for (size_t i = 0; i < points.size(); i += 3) {
    ASSERT_GE(points[i], 0.0f);
    ASSERT_GE(points[i + 1], 0.0f);
    ASSERT_LE(points[i] + points[i + 1], 1.0f + 1e-6f);
    near_corner += points[i] + points[i + 1] < 0.5f;
  }
  EXPECT_NEAR(double(near_corner) / 100000, 0.25, 0.01);
}

// ---- built-in objects ----

struct BuiltinSize {
  const char* name;
  Box box;
  double volume;  // of the exact solid the mesh approximates
};

class BuiltinObject : public ::testing::TestWithParam<BuiltinSize> {};

TEST_P(BuiltinObject, IsClosedOutwardAndAsDocumented) {
  const BuiltinSize& expected = GetParam();
  const ObjectShape shape = builtin_object(expected.name);
  EXPECT_EQ(shape.name, expected.name);
  const object::EdgeReport edges = object::edge_report(shape.triangles);
  EXPECT_TRUE(edges.closed_and_oriented()) << edges.unmatched << " unmatched, " << edges.repeated << " repeated edges";
  const double volume = object::signed_volume(shape.vertices, shape.triangles);
  EXPECT_GT(volume, 0);
  EXPECT_NEAR(volume, expected.volume, 0.03 * expected.volume);  // 48 segments around lose 0.3 %
  const Box box = bounds(shape.vertices);
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(box.low[k], expected.box.low[k], 1e-6) << "axis " << k;
    EXPECT_NEAR(box.high[k], expected.box.high[k], 1e-6) << "axis " << k;
  }
  EXPECT_EQ(shape.point_count(), 2048u);
  EXPECT_LT(max_distance_to_surface(shape), 1e-6);
  EXPECT_TRUE(shape.warnings.empty());
  EXPECT_TRUE(same_bits(shape.points, builtin_object(expected.name).points));
}

constexpr double kPi = 3.14159265358979323846;
INSTANTIATE_TEST_SUITE_P(
    All, BuiltinObject,
    ::testing::Values(BuiltinSize{"box", {{-0.05, -0.03, -0.02}, {0.05, 0.03, 0.02}}, 0.1 * 0.06 * 0.04},
                      // cup: 4 cm outside, 3.6 cm inside, 10 cm tall with a 6 mm bottom; handle: a 5 mm tube
                      // bent through half a circle of 3 cm, reaching x = 0.038 + 0.035.
                      BuiltinSize{"mug",
                                  {{-0.04, -0.05, -0.04}, {0.073, 0.05, 0.04}},
                                  kPi*(0.04 * 0.04 * 0.1 - 0.036 * 0.036 * 0.094) + kPi * 0.005 * 0.005 * kPi * 0.03},
                      // bottle and bowl: the volume of their exact profile turned (Pappus), 0.7146 and 0.1965 litres.
                      BuiltinSize{"bottle", {{-0.035, -0.125, -0.035}, {0.035, 0.125, 0.035}}, 0.0007146},
                      BuiltinSize{"bowl", {{-0.08, -0.03, -0.08}, {0.08, 0.03, 0.08}}, 0.0001965},
                      BuiltinSize{
                          "ball", {{-0.03, -0.03, -0.03}, {0.03, 0.03, 0.03}}, 4.0 / 3.0 * kPi * 0.03 * 0.03 * 0.03},
                      BuiltinSize{"crate", {{-0.2, -0.15, -0.15}, {0.2, 0.15, 0.15}}, 0.4 * 0.3 * 0.3}),
    [](const auto& test_info) { return std::string(test_info.param.name); });

TEST(BuiltinObjects, NamesAndUnknownName) {
  EXPECT_EQ(builtin_object_names(), (std::vector<std::string>{"mug", "bottle", "box", "bowl", "ball", "crate"}));
  expect_error_containing(
      [] { builtin_object("cup"); },
      "unknown built-in object 'cup'; the built-in objects are mug, bottle, box, bowl, ball, crate");
}

TEST(BuiltinObjects, TakeTheOptions) {
  const ObjectShape big = builtin_object("box", {.sample_count = 100, .seed = 9, .scale = 2.0f});
  EXPECT_EQ(big.point_count(), 100u);
  EXPECT_NEAR(bounds(big.vertices).high[0], 0.1, 1e-7);
  EXPECT_FALSE(same_bits(big.points, builtin_object("box", {.sample_count = 100, .seed = 10, .scale = 2.0f}).points));
}

}  // namespace
}  // namespace toho
