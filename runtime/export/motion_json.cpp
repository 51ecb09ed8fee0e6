// The JSON export (write_motion_json, docs/EXPORTS.md): one array per field over the frames,
// not one object per frame, so that a reader can take a field whole (numpy.asarray, pandas).
#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "runtime/export/export_input.hpp"
#include "toho/error.hpp"
#include "toho/motion_export.hpp"
#include "weights_format/safetensors.hpp"

namespace toho {
namespace {

using nlohmann::json;

// The shortest decimal that reads back as the same float: 0.1f is written 0.1, not as the
// double 0.10000000149011612 it widens to.
json number(float value) {
  char text[32];
  const auto printed = std::to_chars(text, text + sizeof text, value);
  double shortest = value;
  std::from_chars(text, printed.ptr, shortest);
  return shortest;
}

// values (rows x (inner... product)) as nested arrays: [rows][dims[0]][dims[1]]...
json nested(std::span<const float> values, std::span<const uint64_t> dims) {
  if (dims.empty()) return number(values[0]);
  json out = json::array();
  const uint64_t step = values.size() / dims[0];
  for (uint64_t i = 0; i < dims[0]; ++i) out.push_back(nested(values.subspan(i * step, step), dims.subspan(1)));
  return out;
}

json per_frame(std::span<const float> values, uint64_t frames, std::vector<uint64_t> inner = {}) {
  inner.insert(inner.begin(), frames);
  return nested(values, inner);
}

json parse_request(std::string_view request_json) {
  if (request_json.empty()) return nullptr;
  try {
    return json::parse(request_json);
  } catch (const json::parse_error& e) {
    throw Error(std::string("the request is not valid JSON: ") + e.what());
  }
}

}  // namespace

void write_motion_json(const std::filesystem::path& path, const MotionExportInput& input, double frame_rate,
                       std::string_view request_json) {
  exports::check_export_input(path, input);
  exports::check_frame_rate(path, frame_rate);
  const GeneratedMotion& m = *input.motion;
  const BodyModel& body = *input.body;
  const uint64_t n = m.frames;

  json document;
  try {
    document["format"] = "toho-motion";
    document["version"] = 1;
    document["name"] = input.name;
    document["request"] = parse_request(request_json);
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
  document["model"] = input.model.name.empty() ? json(nullptr)
                                                : json{{"name", input.model.name},
                                                       {"embedded", input.model.embedded},
                                                       {"provenance", input.model.provenance}};
  json betas = json::array();
  for (const float b : input.betas) betas.push_back(number(b));
  document["body"] = {{"name", body.name}, {"gender", body.gender}, {"betas", betas}};
  document["object"] = input.object == nullptr ? json(nullptr)
                                               : json{{"name", input.object->name},
                                                      {"kind", input.object->is_point_cloud() ? "points" : "mesh"}};
  // What the generator warned about this request (e.g. outside the model's envelope).
  document["warnings"] = m.warnings;
  if (input.support) {
    document["support"] = {{"min", nested(input.support->min, std::vector<uint64_t>{3})},
                           {"max", nested(input.support->max, std::vector<uint64_t>{3})}};
  }
  document["frames"] = n;
  document["fps"] = frame_rate;
  document["duration"] = number(m.time.back());
  document["joint_names"] = kSmplxJointNames;
  document["parents"] = body.parents;
  document["final_object_pose"] = {{"translation", nested(m.final_object_translation, std::vector<uint64_t>{3})},
                                   {"rotation", nested(m.final_object_rotation, std::vector<uint64_t>{3, 3})}};

  json data;
  data["time"] = per_frame(m.time, n);
  data["tau"] = per_frame(m.tau, n);
  data["segment"] = m.segment;
  data["translation"] = per_frame(m.translation, n, {3});
  data["axis_angle"] = per_frame(m.axis_angle, n, {kBodyJoints, 3});
  data["joints"] = per_frame(m.joints, n, {kBodyJoints, 3});
  data["object_translation"] = per_frame(m.object_translation, n, {3});
  data["object_rotation"] = per_frame(m.object_rotation, n, {3, 3});
  if (!m.contacts.empty()) {
    const uint64_t contacts = m.contacts.size() / n;
    data["contacts"] = per_frame(m.contacts, n, {contacts});
    // The contact head's markers, in MODEL-SPEC section 5 order (kFixedMarkerNames after the hand's six).
    if (contacts == 8) {
      document["contact_names"] = std::vector<std::string>(kFixedMarkerNames.begin() + 6, kFixedMarkerNames.end());
    }
  }
  document["frames_data"] = std::move(data);

  const std::string text = document.dump() + "\n";
  weights::write_file_atomically(path.string(), std::as_bytes(std::span(text.data(), text.size())));
}

}  // namespace toho
