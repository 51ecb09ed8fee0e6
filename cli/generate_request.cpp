#include "cli/generate_request.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/commands.hpp"
#include "cli/start_pose_file.hpp"
#include "runtime/math/shortest_number.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho::cli {
namespace {

using nlohmann::json;

}  // namespace

std::shared_ptr<const ObjectShape> load_object_source(const std::string& source, float scale) {
  const auto names = builtin_object_names();
  const bool builtin = std::find(names.begin(), names.end(), source) != names.end();
  ObjectLoadOptions options;
  options.scale = scale;
  return std::make_shared<const ObjectShape>(builtin ? builtin_object(source, options) : load_object(source, options));
}

namespace {

using ObjectCache = std::map<std::pair<std::string, float>, std::shared_ptr<const ObjectShape>>;

// Each (source, scale) is loaded once, however many requests use it.
std::shared_ptr<const ObjectShape> object_for(const std::string& source, float scale, ObjectCache& cache) {
  auto& slot = cache[{source, scale}];
  if (!slot) slot = load_object_source(source, scale);
  return slot;
}

template <typename T, size_t N>
void read_array(const json& value, const std::string& where, std::array<T, N>& out, size_t min_count = N) {
  if (!value.is_array() || value.size() < min_count || value.size() > N) {
    throw UsageError(where + " must be a list of " +
                     (min_count == N ? std::to_string(N) : "up to " + std::to_string(N)) + " numbers, not " +
                     weights::json_excerpt(value));
  }
  for (size_t i = 0; i < value.size(); ++i) {
    if (!value[i].is_number() || !std::isfinite(value[i].get<double>())) {
      throw UsageError(where + "[" + std::to_string(i) + "] is not a finite number");
    }
    out[i] = value[i].get<T>();
  }
}

}  // namespace

namespace {

using runtime::shortest_text;

// The request echo's floats as their shortest text (-0.15, not -0.15000000596046448): read
// back as floats they are the same floats.
template <size_t N>
std::vector<double> echo(const std::array<float, N>& values) {
  std::vector<double> out;
  for (float v : values) out.push_back(runtime::shortest_double(v));
  return out;
}

}  // namespace

ResolvedSegment resolve_segment(const RequestDefaults::Segment& segment, double fps, const std::string& what) {
  constexpr double kDefaultSeconds = 3.15;  // the default model's training segments
  ResolvedSegment r;
  std::ostringstream spec;
  try {
    if (segment.tau) {
      r.tau = parse_tau_spec(*segment.tau);
      r.spec = *segment.tau;
      // Its time: given, else what duration:S@F says, else its frames at fps.
      r.seconds = static_cast<double>(std::max<size_t>(r.tau.size(), 2) - 1) / fps;
      const auto at = segment.tau->find('@');
      if (segment.tau->rfind("duration:", 0) == 0 && at != std::string::npos) {
        r.seconds = static_cast<double>(r.tau.size() - 1) / std::stod(segment.tau->substr(at + 1));
      }
    } else if (segment.frames) {
      r.tau = tau_uniform(*segment.frames);
      spec << "uniform:" << *segment.frames;
      r.spec = spec.str();
      r.seconds = static_cast<double>(std::max<uint32_t>(*segment.frames, 2) - 1) / fps;
    } else {
      const double seconds = segment.duration.value_or(kDefaultSeconds);
      r.tau = tau_from_duration(seconds, fps);
      spec << "duration:" << shortest_text(seconds) << "@" << shortest_text(fps);
      r.spec = spec.str();
      r.seconds = seconds;
    }
  } catch (const Error& e) {
    throw UsageError(what + ": " + e.what());
  }
  if (segment.duration) r.seconds = *segment.duration;
  if (!(r.seconds > 0) || !std::isfinite(r.seconds)) throw UsageError(what + ": the duration must be > 0 seconds");
  return r;
}

std::vector<float> parse_floats(const std::string& text, const std::string& flag, size_t min_count, size_t max_count) {
  std::vector<float> values;
  std::stringstream stream(text);
  for (std::string item; std::getline(stream, item, ',');) {
    size_t used = 0;
    float v = 0;
    try {
      v = std::stof(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && item[used] == ' ') ++used;
    if (item.empty() || used != item.size() || !std::isfinite(v)) {
      throw UsageError(flag + ": '" + item + "' is not a number (in '" + text + "')");
    }
    values.push_back(v);
  }
  if (values.size() < min_count || values.size() > max_count) {
    throw UsageError(flag + " takes " +
                     (min_count == max_count ? std::to_string(min_count)
                                             : std::to_string(min_count) + " to " + std::to_string(max_count)) +
                     " comma-separated numbers, not '" + text + "'");
  }
  return values;
}

void check_rotation_angle(const std::array<float, 3>& axis_angle, const std::string& where) {
  const double angle = std::sqrt(double{axis_angle[0]} * axis_angle[0] + double{axis_angle[1]} * axis_angle[1] +
                                 double{axis_angle[2]} * axis_angle[2]);
  if (!(angle <= kMaxRotationAngle)) {
    throw UsageError(where + ": an angle of " + runtime::shortest_text(angle) + " rad is over the " +
                     std::to_string(static_cast<int>(kMaxRotationAngle)) + " rad limit");
  }
}

bool is_object_scale(double scale) {
  const auto as_float = static_cast<float>(scale);
  return as_float > 0 && std::isfinite(as_float);
}

std::vector<float> start_pose_preset(const std::string& name) {
  if (name != "stand" && name != "rest") {
    throw UsageError("'" + name + "' is not a start pose preset (stand, rest) or a .npz or .json file");
  }
  const std::vector<float> rotations = preset_pose(name);
  std::vector<float> pose_6d;
  for (size_t j = 0; j < kBodyJoints; ++j) {
    Matrix3 r;
    std::copy_n(rotations.begin() + static_cast<std::ptrdiff_t>(9 * j), 9, r.begin());
    const auto r6 = rot6d_from_rotation(r);
    pose_6d.insert(pose_6d.end(), r6.begin(), r6.end());
  }
  return pose_6d;
}

void load_start_pose(const std::string& spec, RequestDefaults& settings) {
  const auto ends_with = [&](const char* suffix) {
    const std::string_view s(suffix);
    return spec.size() > s.size() && spec.compare(spec.size() - s.size(), s.size(), s) == 0;
  };
  const bool file = ends_with(".npz") || ends_with(".json") || std::filesystem::is_regular_file(spec);
  settings.start_translation.reset();
  settings.start_pose_source = spec;
  if (!file) {
    settings.start_pose = start_pose_preset(spec);
    return;
  }
  const std::string& path = spec;
  std::vector<float>& pose_6d = settings.start_pose;
  std::vector<float> axis_angle;
  if (ends_with(".npz")) {
    StartPoseFile read = read_start_pose_npz(path, settings.start_up,
                                             settings.start_body != nullptr ? *settings.start_body : procedural_body());
    axis_angle = std::move(read.axis_angle);
    settings.start_translation = read.translation;
  } else {
    std::ifstream in(path);
    if (!in) throw Error(path + ": cannot open the start pose file");
    const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const json j = weights::parse_bounded_json(text, path);
    if (j.contains("translation"))
      read_array(j["translation"], path + ": 'translation'", settings.start_translation.emplace());
    if (j.contains("pose_6d")) {
      std::array<float, 330> six{};
      read_array(j["pose_6d"], path + ": 'pose_6d'", six);
      pose_6d.assign(six.begin(), six.end());
      return;
    }
    if (!j.contains("pose_axis_angle"))
      throw Error(path + ": needs 'pose_axis_angle' (165 numbers) or 'pose_6d' (330)");
    std::array<float, 165> aa{};
    read_array(j["pose_axis_angle"], path + ": 'pose_axis_angle'", aa);
    axis_angle.assign(aa.begin(), aa.end());
  }
  pose_6d.clear();
  for (size_t jnt = 0; jnt < 55; ++jnt) {
    const auto r6 = rot6d_from_rotation(
        rotation_from_axis_angle({axis_angle[3 * jnt], axis_angle[3 * jnt + 1], axis_angle[3 * jnt + 2]}));
    for (size_t i = 0; i < 6; ++i) {
      if (!std::isfinite(r6[i])) throw Error(path + ": the pose of joint " + std::to_string(jnt) + " is not finite");
      pose_6d.push_back(r6[i]);
    }
  }
}

struct GroundContact::Impl {
  std::unique_ptr<Backend> backend = make_cpu_backend();
  BodyRig rig;
  std::map<std::vector<float>, float> lowest;  // (betas, pose) -> the lowest vertex's y at transl 0
  explicit Impl(const BodyModel& body) : rig(*backend, body) {}
  Tensor upload(std::span<const float> values) {
    Tensor t = backend->create_tensor(values.size());
    backend->write(t, values);
    return t;
  }
};

GroundContact::GroundContact(const BodyModel& body) : body_(body) {}
GroundContact::~GroundContact() = default;

std::array<float, 3> GroundContact::translation(const std::array<float, kBodyShapes>& betas,
                                                const std::vector<float>& pose_6d) {
  if (pose_6d.size() != 6 * kBodyJoints) {
    throw Error("the start pose has " + std::to_string(pose_6d.size()) + " values, expected " +
                std::to_string(6 * kBodyJoints));
  }
  std::vector<float> key(betas.begin(), betas.end());
  key.insert(key.end(), pose_6d.begin(), pose_6d.end());
  if (!impl_) impl_ = std::make_unique<Impl>(body_);
  const auto known = impl_->lowest.find(key);
  if (known != impl_->lowest.end()) return {0.0f, -known->second, 0.0f};
  Impl& d = *impl_;
  const Tensor rot6d = d.upload(pose_6d);
  Tensor rotations = d.backend->create_tensor(9 * kBodyJoints);
  d.backend->rot6d_to_matrix({kBodyJoints}, {&rot6d, &rotations});
  const BodyShapes shapes = d.rig.shape(d.upload(betas), 1, true);
  const std::vector<FramePiece> pieces = {{0, 0, 1}};
  const BodyFrames frames =
      d.rig.pose(shapes, pieces, 1, rotations, d.upload(std::vector<float>(3, 0.0f)), {false, true});
  std::vector<float> vertices(frames.mesh.size());
  d.backend->read(frames.mesh, vertices);
  float lowest = vertices.at(1);
  for (size_t v = 1; v < vertices.size(); v += 3) {
    if (!std::isfinite(vertices[v])) throw Error("the posed body is not finite (a degenerate 6D rotation?)");
    lowest = std::min(lowest, vertices[v]);
  }
  d.lowest.emplace(std::move(key), lowest);
  return {0.0f, -lowest, 0.0f};
}

void apply_name_template(const std::string& name_template, std::vector<CliRequest>& requests) {
  for (auto& r : requests) {
    std::string name;
    for (size_t i = 0; i < name_template.size(); ++i) {
      if (name_template[i] != '{') {
        if (name_template[i] == '}')
          throw UsageError("toho generate: --name '" + name_template + "': a '}' without '{'");
        name += name_template[i];
        continue;
      }
      const size_t close = name_template.find('}', i);
      if (close == std::string::npos)
        throw UsageError("toho generate: --name '" + name_template + "': a '{' without '}'");
      const std::string field = name_template.substr(i + 1, close - i - 1);
      if (field == "id") {
        name += std::to_string(r.id);
      } else if (field == "variation") {
        name += std::to_string(r.variation);
      } else if (field == "task") {
        name += r.request.task;
      } else if (field == "seed") {
        name += std::to_string(r.request.seed);
      } else {
        throw UsageError("toho generate: --name '" + name_template + "': {" + field +
                         "} is not one of {id}, {variation}, {task}, {seed}");
      }
      i = close;
    }
    if (name.empty() || name.front() == '.' || name.find_first_of("/\\") != std::string::npos ||
        name.find('\0') != std::string::npos) {
      throw UsageError("toho generate: --name '" + name_template + "' gives '" + name +
                       "', not a file name (empty, a leading '.', or a '/')");
    }
    r.name = std::move(name);
  }
}

void check_unique_names(const std::vector<CliRequest>& requests) {
  std::map<std::string, const CliRequest*> seen;
  for (const auto& r : requests) {
    const auto [it, fresh] = seen.emplace(r.name, &r);
    if (!fresh) {
      throw UsageError("toho generate: requests " + std::to_string(it->second->id) + " (variation " +
                       std::to_string(it->second->variation) + ") and " + std::to_string(r.id) + " (variation " +
                       std::to_string(r.variation) + ") would both be written as '" + r.name +
                       "': give each line its own id, or a --name with {id} and {variation}");
    }
  }
}

std::vector<CliRequest> build_requests(const RequestDefaults& defaults, const std::string& jsonl_path,
                                       const ModelManifest& manifest, const BodyModel& body, uint64_t max_requests) {
  const std::string limit_hint = "split the file, or run it in parts with --shard K/N (docs/BATCH.md)";
  std::vector<std::pair<RequestDefaults, std::string>> specs;  // (settings, where)
  if (jsonl_path.empty()) {
    specs.emplace_back(defaults, "the command line");
  } else {
    std::ifstream in(jsonl_path);
    if (!in) throw Error(jsonl_path + ": cannot open the requests file");
    std::string line;
    // One pass, which a pipe allows (--requests /dev/stdin): the request past the limit stops
    // it, before a file of a million lines has filled memory with parsed requests.
    uint64_t requests = 0;
    for (size_t number = 1; std::getline(in, line); ++number) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      if (++requests > max_requests) {
        throw UsageError(jsonl_path + ":" + std::to_string(number) + ": more than " + std::to_string(max_requests) +
                         " requests, the limit for one run; " + limit_hint);
      }
      const std::string where = jsonl_path + ":" + std::to_string(number);
      json j;
      try {
        j = weights::parse_bounded_json(line, where);
      } catch (const Error& e) {
        throw UsageError(e.what());
      }
      if (!j.is_object()) throw UsageError(where + ": each line is one JSON object");
      RequestDefaults s = defaults;
      s.id = number - 1;  // the 0-based line number, unless the line says otherwise
      for (const auto& [key, value] : j.items()) {
        const std::string at = where + ": '" + key + "'";
        auto text = [&] {
          if (!value.is_string()) throw UsageError(at + " must be a string");
          return value.get<std::string>();
        };
        auto number_of = [&] {
          if (!value.is_number() || !std::isfinite(value.get<double>()))
            throw UsageError(at + " must be a finite number");
          return value.get<double>();
        };
        if (key == "task") {
          s.task = text();
        } else if (key == "object") {
          s.object = text();
        } else if (key == "object_scale") {
          if (!value.is_number() || !is_object_scale(value.get<double>())) {
            throw UsageError(at + " must be a positive finite number, not " + weights::json_excerpt(value));
          }
          s.object_scale = value.get<float>();
        } else if (key == "support") {
          const std::string mode = text();
          if (mode != "auto" && mode != "none")
            throw UsageError(at + " must be \"auto\" or \"none\", not " + weights::json_excerpt(value));
          s.support = mode == "auto";
        } else if (key == "object_translation") {
          read_array(value, at, s.object_translation);
        } else if (key == "object_rotation") {
          read_array(value, at, s.object_axis_angle);
          check_rotation_angle(s.object_axis_angle, at);
        } else if (key == "betas") {
          s.betas = {};
          read_array(value, at, s.betas, 0);
        } else if (key == "start_pose") {
          try {
            load_start_pose(text(), s);
          } catch (const UsageError& e) {
            throw UsageError(at + ": " + e.what());
          }
        } else if (key == "start_translation") {
          read_array(value, at, s.start_translation.emplace());
        } else if (key == "seed") {
          if (!value.is_number_unsigned()) throw UsageError(at + " must be a non-negative integer");
          s.seed = value.get<uint64_t>();
        } else if (key == "id") {
          if (!value.is_number_unsigned() || value.get<uint64_t>() > kMaxRequestId) {
            throw UsageError(at + " must be an integer in [0, " + std::to_string(kMaxRequestId) + "]");
          }
          s.id = value.get<uint64_t>();
        } else if (key == "variations") {
          if (!value.is_number_unsigned() || value.get<uint64_t>() == 0 || value.get<uint64_t>() > 10000) {
            throw UsageError(at + " must be an integer in [1, 10000]");
          }
          s.variations = value.get<uint32_t>();
        } else if (key == "variation") {
          if (!value.is_number_unsigned() || value.get<uint64_t>() >= 10000) {
            throw UsageError(at + " must be an integer in [0, 10000)");
          }
          s.variation = value.get<uint32_t>();
        } else if (key == "approach_tau" || key == "manipulation_tau") {
          (key == "approach_tau" ? s.approach : s.manipulation).tau = text();
        } else if (key == "frames") {
          // N, or [N, M] for the approach and the manipulation: as --frames.
          const json both = value.is_array() ? value : json::array({value, value});
          if (both.size() != 2) throw UsageError(at + " must be a frame count or a list of two");
          for (int k = 0; k < 2; ++k) {
            if (!both[k].is_number_unsigned() || both[k].get<uint64_t>() == 0 ||
                both[k].get<uint64_t>() > max_tau_frames) {
              throw UsageError(at + " must hold frame counts in [1, " + std::to_string(max_tau_frames) + "], not " +
                               weights::json_excerpt(value));
            }
            (k == 0 ? s.approach : s.manipulation).frames = both[k].get<uint32_t>();
            (k == 0 ? s.approach : s.manipulation).tau.reset();
          }
        } else if (key == "duration") {
          const json both = value.is_array() ? value : json::array({value, value});
          if (both.size() != 2) throw UsageError(at + " must be seconds or a list of two");
          for (int k = 0; k < 2; ++k) {
            if (!both[k].is_number() || !(both[k].get<double>() > 0) || !std::isfinite(both[k].get<double>())) {
              throw UsageError(at + " must hold durations > 0 seconds, not " + weights::json_excerpt(value));
            }
            (k == 0 ? s.approach : s.manipulation).duration = both[k].get<double>();
          }
        } else if (key == "fps") {
          s.fps = number_of();
        } else if (key == "approach_duration") {
          s.approach.duration = number_of();
        } else if (key == "manipulation_duration") {
          s.manipulation.duration = number_of();
        } else {
          throw UsageError(at + " is not a request key (" + std::string(kRequestKeys) + ")");
        }
      }
      specs.emplace_back(std::move(s), where);
    }
    if (specs.empty()) throw UsageError(jsonl_path + ": no requests in the file");
  }

  uint64_t total = 0;
  for (const auto& [s, where] : specs) total += s.variation ? 1 : s.variations;
  if (total > max_requests) {
    throw UsageError((jsonl_path.empty() ? std::string("the command line") : jsonl_path) + ": " +
                     std::to_string(total) + " requests once variations are counted, over the limit of " +
                     std::to_string(max_requests) + " for one run; " + limit_hint);
  }
  ObjectCache objects;
  GroundContact ground(body);
  std::vector<CliRequest> out;
  out.reserve(total);
  for (size_t i = 0; i < specs.size(); ++i) {
    const auto& [s, where] = specs[i];
    if (!(s.fps > 0) || s.fps > 10000) throw UsageError(where + ": fps must be in (0, 10000]");
    CliRequest base;
    base.where = where;
    GenerateRequest& q = base.request;
    q.task = s.task.empty() ? manifest.tasks.at(0) : s.task;
    try {
      q.object = object_for(s.object, s.object_scale, objects);
    } catch (const Error& e) {
      throw Error(where + ": object: " + e.what());
    }
    q.object_translation = s.object_translation;
    q.object_rotation = rotation_from_axis_angle(s.object_axis_angle);
    q.betas = s.betas;
    q.start_pose = s.start_pose;
    try {
      q.start_translation = s.start_translation ? *s.start_translation : ground.translation(s.betas, s.start_pose);
    } catch (const Error& e) {
      throw Error(where + ": start pose: " + e.what());
    }
    q.seed = s.seed;
    const ResolvedSegment a = resolve_segment(s.approach, s.fps, where + ": approach");
    const ResolvedSegment m = resolve_segment(s.manipulation, s.fps, where + ": manipulation");
    // The exports need frames in time order (a glTF animation's times increase); the library
    // itself evaluates any τ order.
    for (const auto& [segment, what] : {std::pair{&a, "approach_tau"}, std::pair{&m, "manipulation_tau"}}) {
      for (size_t k = 1; k < segment->tau.size(); ++k) {
        if (segment->tau[k] < segment->tau[k - 1]) {
          throw UsageError(where + ": " + what + " goes back at value " + std::to_string(k) + " (" +
                           runtime::shortest_text(segment->tau[k]) + " after " +
                           runtime::shortest_text(segment->tau[k - 1]) + "); frames are exported in time order");
        }
      }
    }
    q.approach.tau = a.tau, q.approach.duration_seconds = a.seconds;
    q.manipulation.tau = m.tau, q.manipulation.duration_seconds = m.seconds;
    base.fps = s.fps;
    if (s.support) base.support = support_under(*q.object, q.object_rotation, q.object_translation);
    const uint64_t id = s.id.value_or(0);
    base.id = id;
    // The echo: the request in the reader's own keys, so that a line made of it (the .json
    // export's "request") gives the same motion bit for bit.
    json understood = {{"id", id},
                       {"task", q.task},
                       {"object", s.object},
                       {"object_scale", runtime::shortest_double(s.object_scale)},
                       {"object_translation", echo(s.object_translation)},
                       {"object_rotation", echo(s.object_axis_angle)},
                       {"support", s.support ? "auto" : "none"},
                       {"betas", echo(s.betas)},
                       {"start_pose", s.start_pose_source},
                       {"start_translation", echo(q.start_translation)},
                       {"seed", s.seed},
                       {"variations", s.variations},
                       {"fps", s.fps},
                       {"approach_tau", a.spec},
                       {"approach_duration", a.seconds},
                       {"manipulation_tau", m.spec},
                       {"manipulation_duration", m.seconds}};
    const uint32_t first = s.variation.value_or(0), count = s.variation ? 1 : s.variations;
    for (uint32_t v = first; v < first + count; ++v) {
      CliRequest r = base;
      r.variation = v;
      r.request.stream = latent_stream(id, v);
      r.name = "request_" + std::to_string(id) + (s.variations > 1 || v > 0 ? "_v" + std::to_string(v) : "");
      json u = understood;
      u["variation"] = v;
      r.understood = u.dump();
      out.push_back(std::move(r));
    }
  }
  return out;
}

}  // namespace toho::cli
