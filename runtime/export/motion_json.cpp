// The JSON export (write_motion_json, docs/EXPORTS.md): one array per field over the frames,
// not one object per frame, so that a reader can take a field whole (numpy.asarray, pandas).
#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>
#include <string>
#include <system_error>
#include <vector>

#include "runtime/export/export_input.hpp"
#include "runtime/export/refinement_json.hpp"
#include "runtime/math/shortest_number.hpp"
#include "toho/error.hpp"
#include "toho/motion_export.hpp"
#include "weights_format/safetensors.hpp"

namespace toho {
namespace {

using nlohmann::json;

json number(float value) { return runtime::shortest_double(value); }

// values (rows x (inner... product)) as nested arrays: [rows][dims[0]][dims[1]]...
json nested(std::span<const float> values, std::span<const uint64_t> dims) {
  if (dims.empty()) return number(values[0]);
  json out = json::array();
  const uint64_t step = values.size() / dims[0];
  for (uint64_t i = 0; i < dims[0]; ++i) out.push_back(nested(values.subspan(i * step, step), dims.subspan(1)));
  return out;
}

// The per-frame arrays are most of the file (about 70,000 numbers for 191 frames): written
// straight into the text with to_chars, not built as a JSON tree and dumped (22 ms a motion).
class FramesWriter {
 public:
  explicit FramesWriter(std::string& out) : out_(out) {}
  // "key":[frames][inner...] of values, after the previous field.
  void field(const char* key, std::span<const float> values, uint64_t frames, std::vector<uint64_t> inner = {}) {
    begin(key);
    inner.insert(inner.begin(), frames);
    nested(values, inner);
  }
  void field(const char* key, std::span<const uint8_t> values) {
    begin(key);
    out_ += '[';
    for (size_t i = 0; i < values.size(); ++i) {
      if (i > 0) out_ += ',';
      out_ += static_cast<char>('0' + values[i] % 10);  // segments are 0 or 1
    }
    out_ += ']';
  }

 private:
  void begin(const char* key) {
    out_ += first_ ? "\"" : ",\"";
    first_ = false;
    out_ += key;
    out_ += "\":";
  }
  void nested(std::span<const float> values, std::span<const uint64_t> dims) {
    if (dims.empty()) {
      char text[32];
      out_.append(text, std::to_chars(text, text + sizeof text, values[0]).ptr);  // the shortest float text
      return;
    }
    out_ += '[';
    const uint64_t step = values.size() / dims[0];
    for (uint64_t i = 0; i < dims[0]; ++i) {
      if (i > 0) out_ += ',';
      nested(values.subspan(i * step, step), dims.subspan(1));
    }
    out_ += ']';
  }
  std::string& out_;
  bool first_ = true;
};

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
  if (m.refinement) document["refinement"] = exports::refinement_json(*m.refinement);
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

  const uint64_t contacts = m.contacts.empty() ? 0 : m.contacts.size() / n;
  // The contact head's markers, in docs/MODEL.md, "Stage 3" order (kFixedMarkerNames after the hand's six).
  if (contacts == 8) {
    document["contact_names"] = std::vector<std::string>(kFixedMarkerNames.begin() + 6, kFixedMarkerNames.end());
  }
  // The document, then "frames_data" spliced in as its last key.
  std::string text = document.dump();
  text.pop_back();  // its closing brace
  text.reserve(text.size() + n * 3000);
  text += ",\"frames_data\":{";
  FramesWriter data(text);
  data.field("time", m.time, n);
  data.field("tau", m.tau, n);
  data.field("segment", m.segment);
  data.field("translation", m.translation, n, {3});
  data.field("axis_angle", m.axis_angle, n, {kBodyJoints, 3});
  data.field("joints", m.joints, n, {kBodyJoints, 3});
  data.field("object_translation", m.object_translation, n, {3});
  data.field("object_rotation", m.object_rotation, n, {3, 3});
  if (contacts > 0) data.field("contacts", m.contacts, n, {contacts});
  text += "}}\n";
  weights::write_file_atomically(path.string(), std::as_bytes(std::span(text.data(), text.size())));
}

}  // namespace toho
