// Marker tables: the SMPL-X defaults and user overrides from a JSON file.
#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "toho/body.hpp"
#include "toho/error.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho {
namespace {

// smplx's vertex_ids.py, the "smplx" table.
constexpr std::array<uint32_t, 5> kSmplxRightFingertips = {8079, 7669, 7794, 7905, 8022};
constexpr uint32_t kSmplxLeftHeel = 8846, kSmplxRightHeel = 8635;
constexpr uint32_t kSmplxLeftBigToe = 5770, kSmplxRightBigToe = 8463;
constexpr uint32_t kSmplxLeftSmallToe = 5780, kSmplxRightSmallToe = 8474;
constexpr uint32_t kRightWrist = 21, kRightMiddle1 = 43;

struct Point {
  double x, y, z;
};

Point vertex_at(const BodyModel& body, uint32_t v) {
  return {body.v_template[3 * v], body.v_template[3 * v + 1], body.v_template[3 * v + 2]};
}

double distance2(Point a, Point b) {
  return (a.x - b.x) * (a.x - b.x) + (a.y - b.y) * (a.y - b.y) + (a.z - b.z) * (a.z - b.z);
}

// The vertex nearest `target` among those `keep` accepts (all of them when none is accepted).
template <typename Keep>
uint32_t nearest_vertex(const BodyModel& body, Point target, Keep keep) {
  uint32_t best = 0, best_any = 0;
  double best_d = std::numeric_limits<double>::infinity(), best_any_d = best_d;
  for (uint32_t v = 0; v < body.vertex_count; ++v) {
    const double d = distance2(vertex_at(body, v), target);
    if (d < best_any_d) best_any_d = d, best_any = v;
    if (d < best_d && keep(v)) best_d = d, best = v;
  }
  return std::isinf(best_d) ? best_any : best;
}

uint32_t dominant_joint(const BodyModel& body, uint32_t v) {
  uint32_t best = 0;
  for (uint32_t j = 1; j < kBodyJoints; ++j) {
    if (body.skin_weights[v * kBodyJoints + j] > body.skin_weights[v * kBodyJoints + best]) best = j;
  }
  return best;
}

// The ball of a foot: 70% of the way from the heel to the big toe, on the sole (within 2 cm
// of the lower of the two).
uint32_t ball_of_foot(const BodyModel& body, uint32_t heel, uint32_t toe) {
  const Point h = vertex_at(body, heel), t = vertex_at(body, toe);
  const Point target{h.x + 0.7 * (t.x - h.x), std::min(h.y, t.y), h.z + 0.7 * (t.z - h.z)};
  return nearest_vertex(body, target, [&](uint32_t v) { return vertex_at(body, v).y < target.y + 0.02; });
}

uint32_t vertex_field(const nlohmann::json& value, const std::string& where, uint32_t vertex_count) {
  if (!value.is_number_integer() || value.get<int64_t>() < 0 || value.get<int64_t>() >= int64_t{vertex_count}) {
    throw Error(where + " must be a vertex index in [0, " + std::to_string(vertex_count) + "), not " +
                weights::json_excerpt(value));
  }
  return value.get<uint32_t>();
}

template <size_t N>
void vertex_list(const nlohmann::json& value, const std::string& where, uint32_t vertex_count,
                 std::array<uint32_t, N>& out) {
  if (!value.is_array() || value.size() != N) {
    throw Error(where + " must be a list of " + std::to_string(N) + " vertex indices, not " +
                weights::json_excerpt(value));
  }
  for (size_t i = 0; i < N; ++i) out[i] = vertex_field(value[i], where + "[" + std::to_string(i) + "]", vertex_count);
}

}  // namespace

MarkerTable default_smplx_markers(const BodyModel& body) {
  MarkerTable markers;
  markers.right_fingertips = kSmplxRightFingertips;
  markers.foot_contacts = {kSmplxLeftHeel,
                           kSmplxRightHeel,
                           kSmplxLeftBigToe,
                           kSmplxRightBigToe,
                           kSmplxLeftSmallToe,
                           kSmplxRightSmallToe,
                           0,
                           0};
  const bool has_rest_mesh = body.v_template.size() == size_t{body.vertex_count} * 3 &&
                             body.skin_weights.size() == size_t{body.vertex_count} * kBodyJoints &&
                             body.joint_template.size() == size_t{kBodyJoints} * 3;
  // The ids above must exist before the geometric rules can use them; validate_body_model
  // reports a mesh too small for them.
  if (!has_rest_mesh || body.vertex_count <= kSmplxLeftHeel) return markers;
  // The palm: a right-wrist vertex nearest the point halfway from the wrist joint to the
  // middle finger's base, 3 cm toward the palm (-y in the rest T-pose, palms down).
  const float* j = body.joint_template.data();
  const Point palm{0.5 * (j[3 * kRightWrist] + j[3 * kRightMiddle1]),
                   0.5 * (j[3 * kRightWrist + 1] + j[3 * kRightMiddle1 + 1]) - 0.03,
                   0.5 * (j[3 * kRightWrist + 2] + j[3 * kRightMiddle1 + 2])};
  markers.right_palm = nearest_vertex(body, palm, [&](uint32_t v) { return dominant_joint(body, v) == kRightWrist; });
  markers.foot_contacts[6] = ball_of_foot(body, kSmplxLeftHeel, kSmplxLeftBigToe);
  markers.foot_contacts[7] = ball_of_foot(body, kSmplxRightHeel, kSmplxRightBigToe);
  return markers;
}

MarkerTable load_marker_table(const std::filesystem::path& path, const MarkerTable& base, uint32_t vertex_count) {
  const std::string file = path.string();
  std::ifstream in(path);
  if (!in) throw Error(file + ": cannot open the marker file");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const nlohmann::json json = weights::parse_bounded_json(text, file);
  if (!json.is_object()) throw Error(file + ": a marker file is a JSON object");
  MarkerTable markers = base;
  for (const auto& [key, value] : json.items()) {
    const std::string where = file + ": '" + key + "'";
    if (key == "right_palm") {
      markers.right_palm = vertex_field(value, where, vertex_count);
    } else if (key == "right_fingertips") {
      vertex_list(value, where, vertex_count, markers.right_fingertips);
    } else if (key == "foot_contacts") {
      vertex_list(value, where, vertex_count, markers.foot_contacts);
    } else if (key == "extras") {
      if (!value.is_object()) throw Error(where + " must be an object of name: vertex");
      markers.extras.clear();
      for (const auto& [name, vertex] : value.items()) {
        markers.extras.push_back({name, vertex_field(vertex, where + "['" + name + "']", vertex_count)});
      }
    } else {
      throw Error(where + " is not a marker key (right_palm, right_fingertips, foot_contacts, extras)");
    }
  }
  return markers;
}

}  // namespace toho
