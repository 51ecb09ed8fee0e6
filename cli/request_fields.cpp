#include "cli/request_fields.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/json_floats.hpp"
#include "cli/start_pose_file.hpp"
#include "runtime/math/shortest_number.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho::cli {
namespace {

using nlohmann::json;

// ---- readers: a key's JSON value into the spec

std::string text_of(const json& value, const std::string& at) {
  if (!value.is_string()) throw UsageError(at + " must be a string, not " + weights::json_excerpt(value));
  return value.get<std::string>();
}

uint64_t count_of(const json& value, const std::string& at, uint64_t lowest, uint64_t highest) {
  if (!value.is_number_unsigned() || value.get<uint64_t>() < lowest || value.get<uint64_t>() > highest) {
    throw UsageError(at + " must be an integer in [" + std::to_string(lowest) + ", " + std::to_string(highest) +
                     "], not " + weights::json_excerpt(value));
  }
  return value.get<uint64_t>();
}

// A value for both segments, or a list of two: [approach, manipulation].
std::pair<json, json> both_segments(const json& value, const std::string& at, const char* what) {
  if (!value.is_array()) return {value, value};
  if (value.size() != 2)
    throw UsageError(at + " must be " + what + " or a list of two, not " + weights::json_excerpt(value));
  return {value[0], value[1]};
}

void read_id(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.id = count_of(v, at, 0, kMaxRequestId);
}
void read_task(const json& v, RequestSpec& s, const std::string& at, StartPoses&) { s.task = text_of(v, at); }
void read_object(const json& v, RequestSpec& s, const std::string& at, StartPoses&) { s.object = text_of(v, at); }
void read_object_scale(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  if (!v.is_number() || !is_object_scale(v.get<double>())) {
    throw UsageError(at + " must be a positive finite number, not " + weights::json_excerpt(v));
  }
  s.object_scale = v.get<float>();
}
void read_object_translation(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  read_floats<UsageError>(v, at, s.object_translation);
}
void read_object_rotation(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  read_floats<UsageError>(v, at, s.object_axis_angle);
  check_rotation_angle(s.object_axis_angle, at);
}
void read_support(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  const std::string mode = v.is_string() ? v.get<std::string>() : "";
  if (mode != "auto" && mode != "none") {
    throw UsageError(at + " must be \"auto\" or \"none\", not " + weights::json_excerpt(v));
  }
  s.support = mode == "auto";
}
void read_betas(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.betas = {};
  read_floats<UsageError>(v, at, s.betas, 0);
}
// Loads `source` at the spec's up axis: the pose, and the file's translation (none for a
// preset or a file without one: standing on the ground).
void load_start_pose(const std::string& source, RequestSpec& s, const std::string& at, StartPoses& poses) {
  try {
    const StartPose& pose = poses.get(source, s.start_up);
    s.start_pose_source = source;
    s.start_pose = pose.pose_6d;
    s.start_translation = pose.translation;
  } catch (const UsageError& e) {
    throw UsageError(at + ": " + e.what());
  }
}
void read_start_pose(const json& v, RequestSpec& s, const std::string& at, StartPoses& poses) {
  load_start_pose(text_of(v, at), s, at, poses);
}
// Before start_pose in the table: a pose named with it is read at this axis; one named earlier
// (by a flag, for a line) is read again at it.
void read_start_up(const json& v, RequestSpec& s, const std::string& at, StartPoses& poses) {
  const std::string up = v.is_string() ? v.get<std::string>() : "";
  if (!is_start_up(up)) throw UsageError(at + " must be \"auto\", \"y\" or \"z\", not " + weights::json_excerpt(v));
  s.start_up = up;
  if (s.start_pose && is_npz_start_pose(s.start_pose_source)) load_start_pose(s.start_pose_source, s, at, poses);
}
void read_start_translation(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  read_floats<UsageError>(v, at, s.start_translation.emplace());
}
void read_seed(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.seed = count_of(v, at, 0, ~uint64_t{0});
}
void read_variations(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.variations = static_cast<uint32_t>(count_of(v, at, 1, kMaxVariations));
}
void read_variation(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.variation = static_cast<uint32_t>(count_of(v, at, 0, kMaxVariations - 1));
}
void read_fps(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  const double fps = v.is_number() ? v.get<double>() : NAN;
  if (!(fps > 0 && fps <= kMaxFps)) {
    throw UsageError(at + " must be in (0, " + runtime::shortest_text(kMaxFps) + "], not " + weights::json_excerpt(v));
  }
  s.fps = fps;
}
void read_frames(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  const auto [a, m] = both_segments(v, at, "a frame count");
  // Frames from this source replace a τ spec from an earlier one (a line's over the flags').
  for (auto [segment, value] : {std::pair{&s.approach, &a}, std::pair{&s.manipulation, &m}}) {
    segment->frames = static_cast<uint32_t>(count_of(*value, at, 1, max_tau_frames));
    segment->tau.reset();
  }
}
double seconds_of(const json& v, const std::string& at) {
  const double seconds = v.is_number() ? v.get<double>() : NAN;
  if (!(seconds > 0) || !std::isfinite(seconds)) {
    throw UsageError(at + " must be a duration > 0 seconds, not " + weights::json_excerpt(v));
  }
  return seconds;
}
void read_duration(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  const auto [a, m] = both_segments(v, at, "seconds");
  s.approach.duration = seconds_of(a, at);
  s.manipulation.duration = seconds_of(m, at);
}
void read_approach_tau(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.approach.tau = text_of(v, at);
}
void read_manipulation_tau(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.manipulation.tau = text_of(v, at);
}
void read_approach_duration(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.approach.duration = seconds_of(v, at);
}
void read_manipulation_duration(const json& v, RequestSpec& s, const std::string& at, StartPoses&) {
  s.manipulation.duration = seconds_of(v, at);
}

// ---- flags: the text as the key's JSON value

// Numbers as the JSON reader reads them (to double, then the reader's conversion), so that a
// flag and a key give the same float.
std::vector<double> numbers_in(const std::string& text, const std::string& at) {
  std::vector<double> values;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) {
    const size_t first = item.find_first_not_of(' '), last = item.find_last_not_of(' ');
    const std::string trimmed = first == std::string::npos ? "" : item.substr(first, last - first + 1);
    double v = 0;
    const auto [end, error] = std::from_chars(trimmed.data(), trimmed.data() + trimmed.size(), v);
    if (trimmed.empty() || error != std::errc() || end != trimmed.data() + trimmed.size() || !std::isfinite(v)) {
      throw UsageError(at + ": '" + item + "' is not a number (in '" + text + "')");
    }
    values.push_back(v);
  }
  if (values.empty() || text.back() == ',') throw UsageError(at + ": '" + text + "' is not a list of numbers");
  return values;
}

json count_in(const std::string& text, const std::string& at) {
  uint64_t v = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || error != std::errc() || end != text.data() + text.size()) {
    throw UsageError(at + " must be an integer, not '" + text + "'");
  }
  return v;
}

std::pair<std::string, std::optional<std::string>> split_once(const std::string& text, char separator) {
  const auto at = text.find(separator);
  if (at == std::string::npos) return {text, std::nullopt};
  return {text.substr(0, at), text.substr(at + 1)};
}

json flag_text(const RequestField& f, const std::string& text, const std::string&) { return {{f.key, text}}; }
json flag_number(const RequestField& f, const std::string& text, const std::string& at) {
  const auto v = numbers_in(text, at);
  if (v.size() != 1) throw UsageError(at + " takes one number, not '" + text + "'");
  return {{f.key, v[0]}};
}
json flag_numbers(const RequestField& f, const std::string& text, const std::string& at) {
  return {{f.key, numbers_in(text, at)}};
}
json flag_count(const RequestField& f, const std::string& text, const std::string& at) {
  return {{f.key, count_in(text, at)}};
}
// "N" or "N,M": one value for both segments, or the approach's and the manipulation's.
json flag_counts(const RequestField& f, const std::string& text, const std::string& at) {
  const auto [a, m] = split_once(text, ',');
  if (!m) return {{f.key, count_in(a, at)}};
  return {{f.key, json::array({count_in(a, at), count_in(*m, at)})}};
}
json flag_number_pair(const RequestField& f, const std::string& text, const std::string& at) {
  const auto v = numbers_in(text, at);
  if (v.size() > 2) throw UsageError(at + " takes one or two numbers, not '" + text + "'");
  return {{f.key, v.size() == 1 ? json(v[0]) : json(v)}};
}
// --object-pose X,Y,Z[,RX,RY,RZ]: object_translation, and object_rotation when six.
json flag_object_pose(const RequestField&, const std::string& text, const std::string& at) {
  const auto v = numbers_in(text, at);
  if (v.size() != 3 && v.size() != 6)
    throw UsageError(at + " takes 3 or 6 comma-separated numbers, not '" + text + "'");
  json keys = {{"object_translation", {v[0], v[1], v[2]}}};
  if (v.size() == 6) keys["object_rotation"] = {v[3], v[4], v[5]};
  return keys;
}
// --tau A[;B]: approach_tau and manipulation_tau (one spec: both).
json flag_tau(const RequestField&, const std::string& text, const std::string&) {
  const auto [a, m] = split_once(text, ';');
  return {{"approach_tau", a}, {"manipulation_tau", m.value_or(a)}};
}

// ---- echo: the spec's value as the reader takes it

// Floats as their shortest text (-0.15, not -0.15000000596046448): read back as floats they
// are the same floats.
template <size_t N>
json floats_echo(const std::array<float, N>& values) {
  json out = json::array();
  for (float v : values) out.push_back(runtime::shortest_double(v));
  return out;
}

json echo_id(const RequestSpec&, const ResolvedRequest& r) { return r.id; }
json echo_task(const RequestSpec&, const ResolvedRequest& r) { return r.task; }
json echo_object(const RequestSpec& s, const ResolvedRequest&) { return s.object; }
json echo_object_scale(const RequestSpec& s, const ResolvedRequest&) {
  return runtime::shortest_double(s.object_scale);
}
json echo_object_translation(const RequestSpec& s, const ResolvedRequest&) { return floats_echo(s.object_translation); }
json echo_object_rotation(const RequestSpec& s, const ResolvedRequest&) { return floats_echo(s.object_axis_angle); }
json echo_support(const RequestSpec& s, const ResolvedRequest&) { return s.support ? "auto" : "none"; }
json echo_betas(const RequestSpec& s, const ResolvedRequest&) { return floats_echo(s.betas); }
json echo_start_pose(const RequestSpec& s, const ResolvedRequest&) { return s.start_pose_source; }
json echo_start_up(const RequestSpec& s, const ResolvedRequest&) { return s.start_up; }
json echo_start_translation(const RequestSpec&, const ResolvedRequest& r) { return floats_echo(r.start_translation); }
json echo_seed(const RequestSpec& s, const ResolvedRequest&) { return s.seed; }
json echo_variations(const RequestSpec& s, const ResolvedRequest&) { return s.variations; }
json echo_variation(const RequestSpec&, const ResolvedRequest& r) { return r.variation; }
json echo_fps(const RequestSpec& s, const ResolvedRequest&) { return s.fps; }
json echo_approach_tau(const RequestSpec&, const ResolvedRequest& r) { return r.approach->spec; }
json echo_manipulation_tau(const RequestSpec&, const ResolvedRequest& r) { return r.manipulation->spec; }
json echo_approach_duration(const RequestSpec&, const ResolvedRequest& r) { return r.approach->seconds; }
json echo_manipulation_duration(const RequestSpec&, const ResolvedRequest& r) { return r.manipulation->seconds; }

// The table. Its order is the order keys apply in: frames before the τ specs (a τ spec wins over
// frames from the same source), start_up before start_pose (read at the axis) before start_translation (a pose file's
// own translation gives way to a given one).
const RequestField kFields[] = {
    {"id", nullptr, "N", "N",
     "the request's identity, in [0, 2^32); latents are keyed by seed, id and variation "
     "(default: the 0-based line number)",
     read_id, nullptr, echo_id},
    {"task", "--task", "NAME", "\"NAME\"", "one of the model's tasks (default: the first)", read_task, flag_text,
     echo_task},
    {"object", "--object", "NAME|FILE", "\"NAME\" | \"FILE\"",
     "a built-in object (mug, bottle, box, bowl, ball, crate) or an .obj/.ply mesh or point cloud", read_object,
     flag_text, echo_object},
    {"object_scale", "--object-scale", "S", "S",
     "multiplies every coordinate of the object (default 1; e.g. 0.001 for a mesh in mm)", read_object_scale,
     flag_number, echo_object_scale},
    {"object_translation", "--object-pose", "X,Y,Z[,RX,RY,RZ]", "[X, Y, Z]",
     "the object's initial translation in m (default -0.15,0.92,1.6: on a table 0.87 m high ahead, a little to "
     "the right); the flag's last three numbers are object_rotation",
     read_object_translation, flag_object_pose, echo_object_translation},
    {"object_rotation", nullptr, "[RX,RY,RZ]", "[RX, RY, RZ]", "the object's initial axis-angle rotation (rad)",
     read_object_rotation, nullptr, echo_object_rotation},
    {"support", "--support", "auto|none", "\"auto\" | \"none\"",
     "auto (default): the exported scene has a box under an object that starts at least 2 cm above the floor",
     read_support, flag_text, echo_support},
    {"betas", "--betas", "B0,B1,...", "[B0, B1, ...]", "up to 10 shape coefficients", read_betas, flag_numbers,
     echo_betas},
    {"start_up", "--start-up", "auto|y|z", "\"auto\" | \"y\" | \"z\"",
     "a .npz start pose's up axis (default auto: its up_axis key, else frame 0's body); a z-up file (AMASS) is "
     "turned to y up",
     read_start_up, flag_text, echo_start_up},
    {"start_pose", "--start-pose", "P|FILE", "\"P\" | \"FILE\"",
     "a preset, stand (default) or rest, or a file: .npz (AMASS poses/trans, frame 0) or .json (pose_axis_angle or "
     "pose_6d, translation)",
     read_start_pose, flag_text, echo_start_pose},
    {"start_translation", "--start-translation", "X,Y,Z", "[X, Y, Z]",
     "SMPL-X transl (default: standing on the ground, the lowest vertex at y = 0)", read_start_translation,
     flag_numbers, echo_start_translation},
    {"seed", "--seed", "N", "N", "latent seed (default 0)", read_seed, flag_count, echo_seed},
    {"variations", "--variations", "N", "N", "motions per request, each from its own latent stream (default 1)",
     read_variations, flag_count, echo_variations},
    {"variation", nullptr, "N", "N", "only this one of the request's variations", read_variation, nullptr,
     echo_variation},
    {"fps", "--fps", "F", "F", "frame rate for frames, durations and the exports (default 30)", read_fps, flag_number,
     echo_fps},
    {"frames", "--frames", "N[,M]", "N | [N, M]", "frames of the approach [and manipulation]", read_frames, flag_counts,
     nullptr},
    {"duration", "--duration", "S[,T]", "S | [S, T]",
     "seconds of the approach [and manipulation] (default 3.15 each: the default model's training segments)",
     read_duration, flag_number_pair, nullptr},
    {"approach_tau", "--tau", "SPEC[;SPEC]", "\"SPEC\"",
     "the approach's τ schedule (uniform:N, dense-start:N:Q, dense-end:N:Q, speed:S@N, curve:..., list:..., "
     "duration:S@F); a τ spec wins over frames; the flag's SPEC;SPEC sets both segments, one SPEC both alike",
     read_approach_tau, flag_tau, echo_approach_tau},
    {"manipulation_tau", nullptr, "SPEC", "\"SPEC\"", "the manipulation's τ schedule", read_manipulation_tau, nullptr,
     echo_manipulation_tau},
    {"approach_duration", nullptr, "S", "S", "the approach's seconds", read_approach_duration, nullptr,
     echo_approach_duration},
    {"manipulation_duration", nullptr, "S", "S", "the manipulation's seconds", read_manipulation_duration, nullptr,
     echo_manipulation_duration},
};

}  // namespace

std::span<const RequestField> request_fields() { return kFields; }

const RequestField* request_field_for_flag(std::string_view flag) {
  for (const RequestField& f : kFields) {
    if (f.flag != nullptr && flag == f.flag) return &f;
  }
  return nullptr;
}

std::string request_key_list() {
  std::string out;
  for (const RequestField& f : kFields) out += (out.empty() ? "" : ", ") + std::string(f.key);
  return out;
}

void apply_request_keys(const json& line, RequestSpec& spec, const std::string& where, StartPoses& poses) {
  for (const auto& item : line.items()) {
    const std::string& key = item.key();  // not a structured binding: clang 14 cannot capture one
    const bool known =
        std::any_of(std::begin(kFields), std::end(kFields), [&](const RequestField& f) { return key == f.key; });
    if (!known) throw UsageError(where + ": '" + key + "' is not a request key (" + request_key_list() + ")");
  }
  for (const RequestField& f : kFields) {
    const auto value = line.find(f.key);
    if (value != line.end()) f.read(*value, spec, where + ": '" + f.key + "'", poses);
  }
}

void RequestFlags::take(const RequestField& field, const std::string& text, const std::string& command) {
  const std::string at = command + ": " + field.flag;
  const json keys = field.flag_keys(field, text, at);
  for (const auto& [key, value] : keys.items()) {
    keys_[key] = value;
    at_[key] = at;
  }
}

void RequestFlags::apply(RequestSpec& spec, StartPoses& poses) const {
  for (const RequestField& f : kFields) {
    const auto value = keys_.find(f.key);
    if (value != keys_.end()) f.read(*value, spec, at_.at(f.key), poses);
  }
}

json request_echo(const RequestSpec& spec, const ResolvedRequest& resolved) {
  json out = json::object();
  for (const RequestField& f : kFields) {
    if (f.echo != nullptr) out[f.key] = f.echo(spec, resolved);
  }
  return out;
}

namespace {

// "  --flag FORM" padded to `width`, then the doc, wrapped at 110 columns under the doc column.
void help_line(std::string& out, const std::string& head, const std::string& doc, size_t width) {
  std::string line = head.size() + 1 < width ? head + std::string(width - head.size(), ' ') : head + " ";
  size_t column = line.size();
  std::stringstream words(doc);
  for (std::string word; words >> word;) {
    if (column + word.size() > 110 && column > width) {
      out += line.substr(0, line.find_last_not_of(' ') + 1) + "\n";
      line = std::string(width, ' ');
      column = width;
    }
    line += word + " ";
    column += word.size() + 1;
  }
  out += line.substr(0, line.find_last_not_of(' ') + 1) + "\n";
}

}  // namespace

std::string request_flags_help() {
  std::string out;
  for (const RequestField& f : kFields) {
    if (f.flag != nullptr) help_line(out, std::string("  ") + f.flag + " " + f.form, f.doc, 26);
  }
  return out;
}

std::string request_keys_help() {
  std::string out;
  for (const RequestField& f : kFields) {
    help_line(out, std::string("  ") + f.key + ": " + f.json,
              std::string(f.doc) + (f.flag != nullptr ? std::string(" [") + f.flag + "]" : ""), 34);
  }
  return out;
}

}  // namespace toho::cli
