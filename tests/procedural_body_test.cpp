// The procedural default body: a closed, oriented, genus-0 surface of a plausible adult in the
// SMPL-X rest conventions, with smooth skin weights, shape directions that do what they say
// and move the joints with the mesh, markers where stage 4 and the contact head expect them,
// and the same bits on every build. Also the Catmull-Clark operator it is made with.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <ios>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "runtime/body/procedural/catmull_clark.hpp"
#include "runtime/body/procedural/procedural_body.hpp"
#include "toho/body.hpp"
#include "toho/error.hpp"

namespace toho::testing {
namespace {

using P3 = std::array<double, 3>;
using Matrix = std::array<double, 9>;  // row-major

constexpr uint32_t kPelvis = 0, kLeftKnee = 4, kRightKnee = 5, kLeftAnkle = 7, kRightAnkle = 8, kHead = 15;
constexpr uint32_t kLeftShoulder = 16, kRightShoulder = 17, kLeftElbow = 18, kRightElbow = 19;
constexpr uint32_t kLeftWrist = 20, kRightWrist = 21, kLeftHip = 1, kRightHip = 2;
constexpr uint32_t kLeftEye = 23, kRightEye = 24;
// Right hand joint 1 of thumb, index, middle, ring, pinky (joints 2 and 3 follow).
constexpr std::array<uint32_t, 5> kRightFingerBase = {52, 40, 43, 49, 46};

P3 sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
double dot(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
P3 cross(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double length(const P3& a) { return std::sqrt(dot(a, a)); }

// A posed or shaped copy of the body: vertices and joints, in double.
struct Posed {
  std::vector<P3> vertices, joints;
};

P3 at(const std::vector<float>& flat, size_t i) { return {flat[3 * i], flat[3 * i + 1], flat[3 * i + 2]}; }

// v_template + shapedirs * betas, J + joint_shapedirs * betas.
Posed shaped(const BodyModel& body, const std::array<double, kBodyShapes>& betas) {
  Posed out;
  const uint32_t k = body.shape_count;
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    P3 p = at(body.v_template, v);
    for (int c = 0; c < 3; ++c)
      for (uint32_t s = 0; s < kBodyShapes; ++s) p[c] += betas[s] * body.shapedirs[(size_t{v} * 3 + c) * k + s];
    out.vertices.push_back(p);
  }
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    P3 p = at(body.joint_template, j);
    for (int c = 0; c < 3; ++c)
      for (uint32_t s = 0; s < kBodyShapes; ++s) p[c] += betas[s] * body.joint_shapedirs[(size_t{j} * 3 + c) * k + s];
    out.joints.push_back(p);
  }
  return out;
}

Posed shaped_along(const BodyModel& body, uint32_t direction, double beta) {
  std::array<double, kBodyShapes> betas{};
  betas[direction] = beta;
  return shaped(body, betas);
}

Matrix axis_angle(P3 axis, double angle) {
  const double n = length(axis), x = axis[0] / n, y = axis[1] / n, z = axis[2] / n;
  const double c = std::cos(angle), s = std::sin(angle), t = 1 - c;
  return {t * x * x + c,     t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
          t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c};
}
P3 rotate(const Matrix& m, const P3& p) {
  return {m[0] * p[0] + m[1] * p[1] + m[2] * p[2], m[3] * p[0] + m[4] * p[1] + m[5] * p[2],
          m[6] * p[0] + m[7] * p[1] + m[8] * p[2]};
}
Matrix multiply(const Matrix& a, const Matrix& b) {
  Matrix c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[3 * i + j] += a[3 * i + k] * b[3 * k + j];
  return c;
}

// Forward kinematics and linear blend skinning of the rest body, local rotations per joint.
Posed pose(const BodyModel& body, const std::map<uint32_t, Matrix>& local) {
  const Matrix identity = {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const Posed rest = shaped(body, {});
  std::vector<Matrix> rotation(kBodyJoints);
  std::vector<P3> origin(kBodyJoints);
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    const auto it = local.find(j);
    const Matrix r = it == local.end() ? identity : it->second;
    const int32_t p = body.parents[j];
    if (p < 0) {
      rotation[j] = r, origin[j] = rest.joints[j];
    } else {
      rotation[j] = multiply(rotation[p], r);
      const P3 offset = rotate(rotation[p], sub(rest.joints[j], rest.joints[p]));
      origin[j] = {origin[p][0] + offset[0], origin[p][1] + offset[1], origin[p][2] + offset[2]};
    }
  }
  Posed out;
  out.joints = origin;
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    P3 sum{};
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      const double w = body.skin_weights[size_t{v} * kBodyJoints + j];
      if (w == 0) continue;
      const P3 moved = rotate(rotation[j], sub(rest.vertices[v], rest.joints[j]));
      for (int c = 0; c < 3; ++c) sum[c] += w * (origin[j][c] + moved[c]);
    }
    out.vertices.push_back(sum);
  }
  return out;
}

// The cut of the surface by the plane p[axis] = value, as segments (one per crossed triangle),
// keeping those whose midpoint passes `keep`.
struct Slice {
  std::vector<P3> points;
  double length = 0;
};
template <typename Keep>
Slice slice(const std::vector<P3>& vertices, const std::vector<uint32_t>& faces, int axis, double value, Keep keep) {
  Slice out;
  for (size_t t = 0; t < faces.size(); t += 3) {
    std::vector<P3> cut;
    for (int e = 0; e < 3; ++e) {
      const P3& a = vertices[faces[t + e]];
      const P3& b = vertices[faces[t + (e + 1) % 3]];
      const double da = a[axis] - value, db = b[axis] - value;
      if ((da < 0) == (db < 0)) continue;
      const double s = da / (da - db);
      cut.push_back({a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]), a[2] + s * (b[2] - a[2])});
    }
    if (cut.size() != 2) continue;
    const P3 mid = {(cut[0][0] + cut[1][0]) / 2, (cut[0][1] + cut[1][1]) / 2, (cut[0][2] + cut[1][2]) / 2};
    if (!keep(mid)) continue;
    out.length += length(sub(cut[1], cut[0]));
    out.points.push_back(cut[0]);
    out.points.push_back(cut[1]);
  }
  return out;
}

struct Extent {
  double lo = INFINITY, hi = -INFINITY;
  double size() const { return hi - lo; }
  bool contains(double v) const { return v > lo && v < hi; }
};
Extent extent(const std::vector<P3>& points, int axis) {
  Extent e;
  for (const P3& p : points) e.lo = std::min(e.lo, p[axis]), e.hi = std::max(e.hi, p[axis]);
  return e;
}

double stature(const std::vector<P3>& vertices) { return extent(vertices, 1).size(); }

double weight(const BodyModel& body, uint32_t v, uint32_t joint) {
  return body.skin_weights[size_t{v} * kBodyJoints + joint];
}

class ProceduralBodyTest : public ::testing::Test {
 protected:
  const BodyModel& body = procedural_body();
  const Posed rest = shaped(body, {});
};

TEST_F(ProceduralBodyTest, FillsEverySMPLXField) {
  ASSERT_NO_THROW(validate_body_model(body));
  EXPECT_EQ(body.name, "procedural");
  EXPECT_EQ(body.gender, "neutral");
  EXPECT_EQ(body.shape_count, kBodyShapes);
  EXPECT_GE(body.vertex_count, 3000u);
  EXPECT_LE(body.vertex_count, 10000u);
  EXPECT_TRUE(body.posedirs.empty());
  EXPECT_EQ(body.parents, std::vector<int32_t>(kSmplxParents.begin(), kSmplxParents.end()));
  EXPECT_EQ(body.shapedirs.size(), size_t{body.vertex_count} * 3 * kBodyShapes);
  EXPECT_EQ(body.joint_shapedirs.size(), size_t{kBodyJoints} * 3 * kBodyShapes);
  EXPECT_TRUE(body.markers.extras.empty());
}

TEST_F(ProceduralBodyTest, IsAClosedOrientedManifoldOfGenusZero) {
  std::map<std::pair<uint32_t, uint32_t>, int> directed;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> link(body.vertex_count);
  for (size_t t = 0; t < body.faces.size(); t += 3) {
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = body.faces[t + e], b = body.faces[t + (e + 1) % 3], c = body.faces[t + (e + 2) % 3];
      ASSERT_EQ(++directed[std::make_pair(a, b)], 1)
          << "edge " << a << " -> " << b << " is used twice in one direction";
      link[a].emplace_back(b, c);
    }
  }
  for (const auto& [edge, count] : directed) {
    ASSERT_TRUE(directed.contains({edge.second, edge.first}))
        << "edge " << edge.first << "-" << edge.second << " has one triangle (a hole) or two the same way";
  }
  // Each vertex's triangles form one fan that closes (no pinched vertices).
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    ASSERT_GE(link[v].size(), 3u) << "vertex " << v << " is in " << link[v].size() << " triangles";
    const std::map<uint32_t, uint32_t> next(link[v].begin(), link[v].end());
    ASSERT_EQ(next.size(), link[v].size()) << "vertex " << v;
    const uint32_t start = link[v].front().first;
    uint32_t walk = start;
    size_t steps = 0;
    do {
      const auto it = next.find(walk);
      if (it == next.end()) break;
      walk = it->second;
      ++steps;
    } while (walk != start && steps <= link[v].size());
    EXPECT_EQ(steps, link[v].size()) << "vertex " << v << " has more than one fan, or an open one";
  }
  const int64_t v = body.vertex_count, e = static_cast<int64_t>(directed.size() / 2), f = body.triangle_count();
  EXPECT_EQ(v - e + f, 2) << "Euler characteristic of a sphere";
}

TEST_F(ProceduralBodyTest, HasNoDegenerateTrianglesAndEnclosesAPersonsVolume) {
  double volume = 0, smallest = INFINITY;
  for (size_t t = 0; t < body.faces.size(); t += 3) {
    const P3 &a = rest.vertices[body.faces[t]], &b = rest.vertices[body.faces[t + 1]],
             &c = rest.vertices[body.faces[t + 2]];
    const P3 n = cross(sub(b, a), sub(c, a));
    smallest = std::min(smallest, length(n) / 2);
    volume += dot(a, n) / 6;  // the divergence theorem: positive when normals point out
  }
  EXPECT_GT(smallest, 1e-8) << "square metres";
  // A 1.70 m adult of about 70 kg holds about 0.07 m^3.
  EXPECT_GT(volume, 0.05);
  EXPECT_LT(volume, 0.10);
}

TEST_F(ProceduralBodyTest, StandsInTheSMPLXRestFrame) {
  const Extent y = extent(rest.vertices, 1), x = extent(rest.vertices, 0);
  EXPECT_NEAR(y.size(), 1.70, 0.03) << "stature";
  EXPECT_NEAR(length(rest.joints[kPelvis]), 0.0, 1e-6) << "pelvis joint at the origin";
  EXPECT_NEAR(y.lo, -0.96, 0.03) << "the soles, below the pelvis like SMPL-X's";
  EXPECT_GT(x.size(), 1.5) << "T-pose: the arms out along x";
  // Left is +x; the body faces +z (the nose and the toes are in front of the head and ankles).
  EXPECT_GT(rest.joints[kLeftShoulder][0], 0.15);
  EXPECT_LT(rest.joints[kRightShoulder][0], -0.15);
  EXPECT_GT(extent(rest.vertices, 2).hi, rest.joints[kLeftAnkle][2] + 0.15) << "toes forward";
  // Joints where SMPL-X has them, roughly.
  EXPECT_NEAR(rest.joints[kLeftHip][1], -0.09, 0.02);
  EXPECT_NEAR(rest.joints[kLeftHip][1] - rest.joints[kLeftKnee][1], 0.41, 0.05);
  EXPECT_NEAR(rest.joints[kLeftKnee][1] - rest.joints[kLeftAnkle][1], 0.40, 0.05);
  EXPECT_NEAR(rest.joints[kLeftElbow][0] - rest.joints[kLeftShoulder][0], 0.26, 0.02);
  EXPECT_NEAR(rest.joints[kLeftWrist][0] - rest.joints[kLeftElbow][0], 0.25, 0.02);
  EXPECT_NEAR(rest.joints[kLeftShoulder][1], rest.joints[kLeftWrist][1], 0.01) << "arms horizontal";
  // Every joint lies inside the body's bounding box, and the eyes inside the head.
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    for (int c = 0; c < 3; ++c)
      EXPECT_TRUE(extent(rest.vertices, c).contains(rest.joints[j][c])) << kSmplxJointNames[j];
  }
  EXPECT_GT(rest.joints[kLeftEye][1], rest.joints[kHead][1]);
  EXPECT_GT(rest.joints[kLeftEye][0], 0);
  EXPECT_LT(rest.joints[kRightEye][0], 0);
}

TEST_F(ProceduralBodyTest, TorsoHasChestWaistAndHips) {
  auto width_at = [&](double y) {
    return extent(slice(rest.vertices, body.faces, 1, y, [](const P3& p) { return std::fabs(p[0]) < 0.25; }).points, 0)
        .size();
  };
  const double hips = width_at(-0.05), waist = width_at(0.15), chest = width_at(0.30);
  EXPECT_GT(hips, waist + 0.04);
  EXPECT_GT(chest, waist + 0.02);
  EXPECT_NEAR(waist, 0.27, 0.04);
  const double neck = width_at(0.53), head = width_at(0.64);
  EXPECT_LT(neck, head - 0.02) << "a neck under a wider head";
}

TEST_F(ProceduralBodyTest, SkinWeightsAreConvexLocalAndSmooth) {
  size_t most = 0;
  std::vector<double> strongest(kBodyJoints, 0.0);
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    double sum = 0;
    size_t influences = 0;
    for (uint32_t j = 0; j < kBodyJoints; ++j) {
      const double w = weight(body, v, j);
      ASSERT_GE(w, 0.0) << "vertex " << v;
      sum += w;
      influences += w > 0;
      strongest[j] = std::max(strongest[j], w);
    }
    ASSERT_NEAR(sum, 1.0, 1e-5) << "vertex " << v;
    most = std::max(most, influences);
  }
  EXPECT_LE(most, 8u) << "a few joints per vertex";
  for (uint32_t j = 0; j < kBodyJoints; ++j) {
    if (j == kLeftEye || j == kRightEye) {
      EXPECT_EQ(strongest[j], 0.0) << kSmplxJointNames[j];
    } else {
      EXPECT_GE(strongest[j], 0.3) << kSmplxJointNames[j] << " moves no vertex";
    }
  }
  // Neighbouring vertices differ little: joints blend over several rows, no seams to tear.
  double jump = 0;
  for (size_t t = 0; t < body.faces.size(); t += 3) {
    const uint32_t a = body.faces[t], b = body.faces[t + 1];
    for (uint32_t j = 0; j < kBodyJoints; ++j)
      jump = std::max(jump, std::fabs(weight(body, a, j) - weight(body, b, j)));
  }
  EXPECT_LT(jump, 0.3);
}

TEST_F(ProceduralBodyTest, ElbowsAndKneesBendWithoutTearing) {
  // 100 degrees at both elbows and knees, 40 at the spine, fingers curled.
  std::map<uint32_t, Matrix> local = {
      {kLeftElbow, axis_angle({0, 1, 0}, -1.75)}, {kRightElbow, axis_angle({0, 1, 0}, 1.75)},
      {kLeftKnee, axis_angle({1, 0, 0}, 1.75)},   {kRightKnee, axis_angle({1, 0, 0}, 1.75)},
      {3, axis_angle({1, 0, 0}, 0.35)},           {6, axis_angle({1, 0, 0}, 0.35)},
  };
  for (uint32_t finger = 1; finger < 5; ++finger)
    for (uint32_t k = 0; k < 3; ++k) local[kRightFingerBase[finger] + k] = axis_angle({0, 0, 1}, 1.2);
  const Posed bent = pose(body, local);
  double stretch = 0;
  for (size_t t = 0; t < body.faces.size(); t += 3) {
    for (int e = 0; e < 3; ++e) {
      const uint32_t a = body.faces[t + e], b = body.faces[t + (e + 1) % 3];
      stretch = std::max(
          stretch, length(sub(bent.vertices[a], bent.vertices[b])) / length(sub(rest.vertices[a], rest.vertices[b])));
    }
  }
  EXPECT_LT(stretch, 3.0) << "an edge stretched that much has torn the surface";
  // The forearm went forward, the shank back.
  EXPECT_GT(bent.joints[kLeftWrist][2], rest.joints[kLeftWrist][2] + 0.2);
  EXPECT_LT(bent.joints[kLeftAnkle][2], rest.joints[kLeftAnkle][2] - 0.3);
}

TEST_F(ProceduralBodyTest, FingersAreSeparateAndFingerThick) {
  for (uint32_t finger = 1; finger < 5; ++finger) {
    // The middle phalanx, cut across halfway between joints 2 and 3.
    const P3 a = rest.joints[kRightFingerBase[finger] + 1], b = rest.joints[kRightFingerBase[finger] + 2];
    const P3 mid = {(a[0] + b[0]) / 2, (a[1] + b[1]) / 2, (a[2] + b[2]) / 2};
    const Slice cut = slice(rest.vertices, body.faces, 0, mid[0], [&](const P3& p) {
      return std::fabs(p[1] - mid[1]) < 0.02 && std::fabs(p[2] - mid[2]) < 0.011;
    });
    ASSERT_FALSE(cut.points.empty()) << kSmplxJointNames[kRightFingerBase[finger]];
    const double thickness = extent(cut.points, 1).size(), width = extent(cut.points, 2).size();
    EXPECT_GT(thickness, 0.014) << kSmplxJointNames[kRightFingerBase[finger]];
    EXPECT_LT(thickness, 0.021) << kSmplxJointNames[kRightFingerBase[finger]];
    EXPECT_LT(width, 0.0215) << kSmplxJointNames[kRightFingerBase[finger]] << " touches a neighbour";
  }
  // Between neighbouring fingers, halfway along the proximal phalanges, there is air.
  for (uint32_t finger = 1; finger < 4; ++finger) {
    const uint32_t here = kRightFingerBase[finger], next = kRightFingerBase[finger + 1];
    const P3 a = rest.joints[here], b = rest.joints[here + 1], c = rest.joints[next], d = rest.joints[next + 1];
    const double x = (a[0] + b[0] + c[0] + d[0]) / 4;
    const double gap_z = (a[2] + b[2] + c[2] + d[2]) / 4, y = (a[1] + b[1]) / 2;
    const Slice cut = slice(rest.vertices, body.faces, 0, x, [&](const P3& p) {
      return std::fabs(p[1] - y) < 0.003 && std::fabs(p[2] - gap_z) < 0.0015;
    });
    EXPECT_TRUE(cut.points.empty()) << "no gap beside " << kSmplxJointNames[here];
  }
}

TEST_F(ProceduralBodyTest, FingertipMarkersEndTheirFingers) {
  const auto& tips = body.markers.right_fingertips;
  const P3 wrist = rest.joints[kRightWrist];
  for (uint32_t finger = 0; finger < 5; ++finger) {
    const uint32_t third = kRightFingerBase[finger] + 2;
    const P3 tip = rest.vertices[tips[finger]];
    EXPECT_GT(weight(body, tips[finger], third), 0.6) << kSmplxJointNames[third];
    const P3 along = sub(rest.joints[third], rest.joints[third - 1]);
    EXPECT_GT(dot(sub(tip, rest.joints[third]), along), 0) << "beyond the last joint: " << kSmplxJointNames[third];
    EXPECT_GT(length(sub(tip, wrist)), length(sub(rest.joints[third], wrist)));
    // Nothing of the finger reaches further along it.
    for (uint32_t v = 0; v < body.vertex_count; ++v) {
      if (weight(body, v, third) > 0.5) {
        ASSERT_LE(dot(sub(rest.vertices[v], rest.joints[third]), along),
                  dot(sub(tip, rest.joints[third]), along) + 1e-9);
      }
    }
  }
  // A fingertip moves with its own finger only (stage 4 reads the five as independent points).
  for (uint32_t finger = 0; finger < 5; ++finger) {
    for (uint32_t other = 0; other < 5; ++other) {
      if (other == finger) continue;
      for (uint32_t k = 0; k < 3; ++k) {
        EXPECT_EQ(weight(body, tips[finger], kRightFingerBase[other] + k), 0.0)
            << "fingertip " << finger << " follows " << kSmplxJointNames[kRightFingerBase[other] + k];
      }
    }
  }
  // The fingertips are the five different fingers, index to pinky across the hand.
  EXPECT_GT(rest.vertices[tips[1]][2], rest.vertices[tips[2]][2]);
  EXPECT_GT(rest.vertices[tips[2]][2], rest.vertices[tips[3]][2]);
  EXPECT_GT(rest.vertices[tips[3]][2], rest.vertices[tips[4]][2]);
  EXPECT_GT(rest.vertices[tips[0]][2], rest.vertices[tips[1]][2] + 0.03) << "the thumb points forward";
}

TEST_F(ProceduralBodyTest, PalmMarkerIsOnThePalmAndOnlyTheWristMovesIt) {
  const uint32_t palm = body.markers.right_palm;
  const P3 p = rest.vertices[palm], wrist = rest.joints[kRightWrist], middle = rest.joints[kRightFingerBase[2]];
  EXPECT_NEAR(weight(body, palm, kRightWrist), 1.0, 1e-6);
  EXPECT_LT(p[1], wrist[1] - 0.01) << "the palmar side faces down";
  EXPECT_LT(p[0], wrist[0] - 0.02) << "between the wrist and the knuckles";
  EXPECT_GT(p[0], middle[0] + 0.02);
  EXPECT_NEAR(p[2], (wrist[2] + middle[2]) / 2, 0.025);
  // Curling every finger leaves it where it was.
  std::map<uint32_t, Matrix> curl;
  for (uint32_t base : kRightFingerBase)
    for (uint32_t k = 0; k < 3; ++k) curl[base + k] = axis_angle({0, 0, 1}, 0.8);
  const Posed curled = pose(body, curl);
  EXPECT_LT(length(sub(curled.vertices[palm], p)), 1e-9);
  for (uint32_t finger = 0; finger < 5; ++finger) {
    EXPECT_GT(length(sub(curled.vertices[body.markers.right_fingertips[finger]],
                         rest.vertices[body.markers.right_fingertips[finger]])),
              0.02);
  }
}

TEST_F(ProceduralBodyTest, FootMarkersAreOnTheSoles) {
  const auto& m = body.markers.foot_contacts;  // L/R heel, big toe, small toe, ball
  const double floor = extent(rest.vertices, 1).lo;
  for (uint32_t i = 0; i < 8; ++i) {
    const P3 p = rest.vertices[m[i]];
    const bool left = i % 2 == 0;
    EXPECT_LT(p[1], floor + 0.015) << "marker " << i << " is not on the sole";
    EXPECT_EQ(p[0] > 0, left) << "marker " << i << " is on the wrong foot";
  }
  for (uint32_t side = 0; side < 2; ++side) {
    const P3 ankle = rest.joints[side == 0 ? kLeftAnkle : kRightAnkle];
    const P3 heel = rest.vertices[m[side]], big = rest.vertices[m[2 + side]], small = rest.vertices[m[4 + side]],
             ball = rest.vertices[m[6 + side]];
    EXPECT_LT(heel[2], ankle[2] - 0.02) << "the heel is behind the ankle";
    EXPECT_GT(ball[2], ankle[2] + 0.08);
    EXPECT_GT(big[2], ball[2] + 0.01) << "the toes are in front of the ball";
    EXPECT_GT(small[2], ball[2]);
    EXPECT_LT(std::fabs(big[0]), std::fabs(small[0]) - 0.02) << "the big toe is on the inner side";
  }
}

TEST_F(ProceduralBodyTest, ShapeDirectionsDoWhatTheySay) {
  const auto along = [&](uint32_t k, double beta) { return shaped_along(body, k, beta); };
  // 0: stature, a few centimetres per standard deviation, every joint above the floor rises.
  const double gain = stature(along(0, 1).vertices) - stature(rest.vertices);
  EXPECT_GT(gain, 0.04);
  EXPECT_LT(gain, 0.10);
  for (uint32_t j = 0; j < kBodyJoints; ++j)
    EXPECT_GT(body.joint_shapedirs[(size_t{j} * 3 + 1) * kBodyShapes + 0], 0) << kSmplxJointNames[j];
  // 1: girth: the waist grows.
  auto waist = [&](const Posed& p) {
    return slice(p.vertices, body.faces, 1, 0.15, [](const P3& q) { return std::fabs(q[0]) < 0.25; }).length;
  };
  EXPECT_GT(waist(along(1, 1)) - waist(rest), 0.03) << "waist circumference, metres";
  EXPECT_GT(waist(rest), 0.65);
  EXPECT_LT(waist(rest), 0.90);
  // 2: longer legs, the stature kept.
  const Posed legs = along(2, 1);
  EXPECT_LT(legs.joints[kLeftAnkle][1] - legs.joints[kLeftHip][1],
            rest.joints[kLeftAnkle][1] - rest.joints[kLeftHip][1] - 0.02);
  EXPECT_NEAR(stature(legs.vertices), stature(rest.vertices), 0.015);
  // 3: shoulders, 4: hips, 5: arms.
  EXPECT_GT(along(3, 1).joints[kLeftShoulder][0], rest.joints[kLeftShoulder][0] + 0.005);
  EXPECT_GT(along(4, 1).joints[kLeftHip][0], rest.joints[kLeftHip][0] + 0.003);
  EXPECT_GT(along(5, 1).joints[kLeftWrist][0] - along(5, 1).joints[kLeftShoulder][0],
            rest.joints[kLeftWrist][0] - rest.joints[kLeftShoulder][0] + 0.015);
  // 6: belly, 7: chest, forward.
  auto front_at = [&](const Posed& p, double y) {
    return extent(slice(p.vertices, body.faces, 1, y, [](const P3& q) { return std::fabs(q[0]) < 0.25; }).points, 2).hi;
  };
  EXPECT_GT(front_at(along(6, 1), 0.15), front_at(rest, 0.15) + 0.01);
  EXPECT_GT(front_at(along(7, 1), 0.32), front_at(rest, 0.32) + 0.01);
  // 8: head: the crown rises, the neck stays.
  EXPECT_GT(extent(along(8, 1).vertices, 1).hi, extent(rest.vertices, 1).hi + 0.005);
  EXPECT_NEAR(along(8, 1).joints[12][1], rest.joints[12][1], 1e-6);
  // 9: hands and feet: longer fingers, longer feet.
  const uint32_t index_tip = kRightFingerBase[1] + 2;
  EXPECT_GT(length(sub(along(9, 1).joints[index_tip], along(9, 1).joints[kRightWrist])),
            length(sub(rest.joints[index_tip], rest.joints[kRightWrist])) + 0.005);
  EXPECT_GT(extent(along(9, 1).vertices, 2).hi, extent(rest.vertices, 2).hi + 0.008);
}

TEST_F(ProceduralBodyTest, ShapedJointsStayInsideTheShapedLimbs) {
  for (uint32_t k = 0; k < kBodyShapes; ++k) {
    for (double beta : {-2.0, 2.0}) {
      const Posed p = shaped_along(body, k, beta);
      const std::string at = "direction " + std::to_string(k) + ", beta " + std::to_string(beta);
      for (uint32_t knee : {kLeftKnee, kRightKnee}) {
        const P3 j = p.joints[knee];
        const Slice cut = slice(p.vertices, body.faces, 1, j[1], [&](const P3& q) { return (q[0] > 0) == (j[0] > 0); });
        EXPECT_TRUE(extent(cut.points, 0).contains(j[0]) && extent(cut.points, 2).contains(j[2])) << "knee, " << at;
      }
      for (uint32_t joint : {kLeftElbow, kRightElbow, kLeftWrist, kRightWrist}) {
        const P3 j = p.joints[joint];
        const Slice cut = slice(p.vertices, body.faces, 0, j[0], [&](const P3& q) { return q[1] > j[1] - 0.1; });
        EXPECT_TRUE(extent(cut.points, 1).contains(j[1]) && extent(cut.points, 2).contains(j[2]))
            << kSmplxJointNames[joint] << ", " << at;
      }
      const P3 head = p.joints[kHead];
      const Slice cut = slice(p.vertices, body.faces, 1, head[1], [](const P3& q) { return std::fabs(q[0]) < 0.15; });
      EXPECT_TRUE(extent(cut.points, 0).contains(head[0]) && extent(cut.points, 2).contains(head[2])) << "head, " << at;
    }
  }
}

TEST_F(ProceduralBodyTest, IsTheSameBitsEveryBuild) {
  const BodyModel again = body::procedural::build_procedural_body();
  auto same = [](const std::vector<float>& a, const std::vector<float>& b) {
    return a.size() == b.size() && std::memcmp(a.data(), b.data(), a.size() * sizeof(float)) == 0;
  };
  EXPECT_TRUE(same(again.v_template, body.v_template));
  EXPECT_TRUE(same(again.shapedirs, body.shapedirs));
  EXPECT_TRUE(same(again.skin_weights, body.skin_weights));
  EXPECT_TRUE(same(again.joint_template, body.joint_template));
  EXPECT_TRUE(same(again.joint_shapedirs, body.joint_shapedirs));
  EXPECT_EQ(again.faces, body.faces);
  EXPECT_EQ(again.markers.vertices(), body.markers.vertices());
  // Every thread gets the one built copy.
  std::vector<const BodyModel*> seen(4);
  std::vector<std::thread> threads;
  for (auto& s : seen) threads.emplace_back([&s] { s = &procedural_body(); });
  for (auto& t : threads) t.join();
  for (const BodyModel* s : seen) EXPECT_EQ(s, &body);
}

// The body is built from + - * / and sqrt only (no libm trigonometry, no FMA contraction), so
// its bits do not depend on the machine, the instruction set or the compiler (checked with GCC
// -O1..-O3 at x86-64, x86-64-v3 and native, and clang). Changing the body on purpose changes
// this number: print the new one and update it.
TEST_F(ProceduralBodyTest, IsTheSameBitsOnEveryMachine) {
  uint64_t hash = 1469598103934665603ull;  // FNV-1a
  auto mix = [&](const auto& values) {
    const auto* bytes = reinterpret_cast<const unsigned char*>(values.data());
    for (size_t i = 0; i < values.size() * sizeof(values[0]); ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  };
  mix(body.v_template);
  mix(body.shapedirs);
  mix(body.skin_weights);
  mix(body.joint_template);
  mix(body.joint_shapedirs);
  mix(body.faces);
  mix(body.markers.vertices());
  EXPECT_EQ(hash, 0x46dc734460d394b1ull) << std::hex << "the body's bits are now 0x" << hash;
}

TEST_F(ProceduralBodyTest, BuildsQuickly) {
  const auto start = std::chrono::steady_clock::now();
  const BodyModel built = body::procedural::build_procedural_body();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_EQ(built.vertex_count, body.vertex_count);
  // Well under 0.5 s on an idle core; the bound leaves room for a loaded test machine.
  EXPECT_LT(seconds, 2.0);
  RecordProperty("build_seconds", std::to_string(seconds));
}

// Catmull-Clark on a cube: the counts of one step, affine non-negative rows, a closed result
// inside the cube, and composition equal to applying the steps one after the other.
TEST(CatmullClarkTest, SubdividesACubeIntoAClosedQuadMesh) {
  const std::vector<std::vector<uint32_t>> cube = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                                   {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
  const std::vector<double> corners = {-1, -1, -1, 1, -1, -1, 1, 1, -1, -1, 1, -1,
                                       -1, -1, 1,  1, -1, 1,  1, 1, 1,  -1, 1, 1};
  const body::procedural::Subdivision one = body::procedural::catmull_clark(cube, 8);
  EXPECT_EQ(one.op.row_count(), 8u + 12u + 6u);
  EXPECT_EQ(one.quads.size(), 24u);
  for (uint32_t r = 0; r < one.op.row_count(); ++r) {
    double sum = 0;
    for (uint32_t k = one.op.offsets[r]; k < one.op.offsets[r + 1]; ++k) {
      EXPECT_GE(one.op.values[k], 0.0);
      sum += one.op.values[k];
    }
    EXPECT_NEAR(sum, 1.0, 1e-12);
  }
  std::vector<std::vector<uint32_t>> quads;
  for (const auto& q : one.quads) quads.emplace_back(q.begin(), q.end());
  const body::procedural::Subdivision two = body::procedural::catmull_clark(quads, one.op.row_count());
  const std::vector<double> stepwise = body::procedural::apply(two.op, body::procedural::apply(one.op, corners, 3), 3);
  const std::vector<double> composed = body::procedural::apply(body::procedural::compose(two.op, one.op), corners, 3);
  ASSERT_EQ(stepwise.size(), composed.size());
  for (size_t i = 0; i < composed.size(); ++i) {
    EXPECT_NEAR(stepwise[i], composed[i], 1e-12);
    EXPECT_LT(std::fabs(composed[i]), 1.0);
  }
  // A corner of the cube moves to (5/9)(1,1,1) after one step (valence 3).
  EXPECT_NEAR(body::procedural::apply(one.op, corners, 3)[18], 5.0 / 9.0, 1e-12);
  std::set<std::pair<uint32_t, uint32_t>> directed;
  for (const auto& q : two.quads)
    for (int e = 0; e < 4; ++e) EXPECT_TRUE(directed.emplace(q[e], q[(e + 1) % 4]).second);
  for (const auto& [a, b] : directed) EXPECT_TRUE(directed.contains({b, a}));
}

TEST(CatmullClarkTest, RejectsAnOpenMesh) {
  const std::vector<std::vector<uint32_t>> open_box = {
      {0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {1, 2, 6, 5}, {2, 3, 7, 6}};
  EXPECT_THROW(body::procedural::catmull_clark(open_box, 8), Error);
}

}  // namespace
}  // namespace toho::testing
