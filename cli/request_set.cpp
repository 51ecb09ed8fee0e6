#include "cli/request_set.hpp"

#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "cli/commands.hpp"
#include "cli/request_fields.hpp"
#include "runtime/math/shortest_number.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho::cli {
namespace {

using nlohmann::json;

// What reading the lines loads once and shares: objects by (source, scale), ground contacts.
class LineReader {
 public:
  LineReader(const ModelManifest& manifest, const BodyModel& body, StartPoses& poses)
      : manifest_(manifest), ground_(body), poses_(poses) {}

  std::shared_ptr<const RequestLine> finish(RequestSpec spec, std::string where) {
    auto line = std::make_shared<RequestLine>();
    if (spec.task.empty()) spec.task = manifest_.tasks.at(0);
    if (!spec.start_pose) spec.start_pose = poses_.get(spec.start_pose_source).pose_6d;
    try {
      auto& object = objects_[{spec.object, spec.object_scale}];
      if (!object) object = load_object_source(spec.object, spec.object_scale);
      line->object = object;
    } catch (const Error& e) {
      throw Error(where + ": object: " + e.what());
    }
    try {
      line->start_translation =
          spec.start_translation ? *spec.start_translation : ground_.translation(spec.betas, *spec.start_pose);
    } catch (const Error& e) {
      throw Error(where + ": start pose: " + e.what());
    }
    // The schedules are worked out again when the request is made; here only to refuse a bad
    // one before any work. The exports need frames in time order (a glTF animation's times
    // increase); the library itself evaluates any τ order.
    const ResolvedSegment a = resolve_segment(spec.approach, spec.fps, where + ": approach");
    const ResolvedSegment m = resolve_segment(spec.manipulation, spec.fps, where + ": manipulation");
    for (const auto& [segment, what] : {std::pair{&a, "approach_tau"}, std::pair{&m, "manipulation_tau"}}) {
      for (size_t k = 1; k < segment->tau.size(); ++k) {
        if (segment->tau[k] < segment->tau[k - 1]) {
          throw UsageError(where + ": " + what + " goes back at value " + std::to_string(k) + " (" +
                           runtime::shortest_text(segment->tau[k]) + " after " +
                           runtime::shortest_text(segment->tau[k - 1]) + "); frames are exported in time order");
        }
      }
    }
    if (spec.support) {
      line->support =
          support_under(*line->object, rotation_from_axis_angle(spec.object_axis_angle), spec.object_translation);
    }
    line->spec = std::move(spec);
    line->where = std::move(where);
    return line;
  }

 private:
  const ModelManifest& manifest_;
  std::map<std::pair<std::string, float>, std::shared_ptr<const ObjectShape>> objects_;
  GroundContact ground_;
  StartPoses& poses_;
};

void add_variations(std::shared_ptr<const RequestLine> line, std::vector<RequestEntry>& out) {
  const RequestSpec& s = line->spec;
  const uint32_t first = s.variation.value_or(0), count = s.variation ? 1 : s.variations;
  for (uint32_t v = first; v < first + count; ++v) {
    RequestEntry e;
    e.line = line;
    e.variation = v;
    e.name = "request_" + std::to_string(e.id()) + (s.variations > 1 || v > 0 ? "_v" + std::to_string(v) : "");
    out.push_back(std::move(e));
  }
}

}  // namespace

std::shared_ptr<const ObjectShape> load_object_source(const std::string& source, float scale) {
  const auto names = builtin_object_names();
  const bool builtin = std::find(names.begin(), names.end(), source) != names.end();
  ObjectLoadOptions options;
  options.scale = scale;
  return std::make_shared<const ObjectShape>(builtin ? builtin_object(source, options) : load_object(source, options));
}

std::vector<RequestEntry> read_requests(const RequestSpec& defaults, const std::string& jsonl_path,
                                        const ModelManifest& manifest, const BodyModel& body, uint64_t max_requests,
                                        StartPoses& poses) {
  const std::string limit_hint = "split the file, or run it in parts with --shard K/N (docs/BATCH.md)";
  LineReader reader(manifest, body, poses);
  std::vector<RequestEntry> out;
  const auto over_limit = [&](const std::string& where, uint64_t count) {
    return UsageError(where + ": " + std::to_string(count) +
                      " requests once variations are counted, over the limit of " + std::to_string(max_requests) +
                      " for one run; " + limit_hint);
  };
  if (jsonl_path.empty()) {
    if (defaults.variation.value_or(0) == 0 && defaults.variations > max_requests) {
      throw over_limit("the command line", defaults.variations);
    }
    add_variations(reader.finish(defaults, "the command line"), out);
    return out;
  }
  // "-" is standard input. One pass, which a pipe allows: the request past the limit stops it,
  // before a file of a million lines has filled memory.
  std::ifstream file;
  const bool from_stdin = jsonl_path == "-";
  if (!from_stdin) {
    file.open(jsonl_path);
    if (!file) throw Error(jsonl_path + ": cannot open the requests file");
  }
  std::istream& in = from_stdin ? std::cin : file;
  const std::string name = from_stdin ? "stdin" : jsonl_path;
  uint64_t lines = 0, requests = 0;
  std::vector<std::pair<RequestSpec, std::string>> lines_read;  // (spec, where)
  std::string text;
  for (size_t number = 1; std::getline(in, text); ++number) {
    if (text.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::string where = name + ":" + std::to_string(number);
    if (++lines > max_requests) {
      throw UsageError(where + ": more than " + std::to_string(max_requests) + " requests, the limit for one run; " +
                       limit_hint);
    }
    json j;
    try {
      j = weights::parse_bounded_json(text, where);
    } catch (const Error& e) {
      throw UsageError(e.what());
    }
    if (!j.is_object()) throw UsageError(where + ": each line is one JSON object");
    RequestSpec spec = defaults;
    spec.id = number - 1;  // the 0-based line number, unless the line says otherwise
    apply_request_keys(j, spec, where, poses);
    requests += spec.variation ? 1 : spec.variations;
    if (requests > max_requests) throw over_limit(where, requests);
    lines_read.emplace_back(std::move(spec), where);
  }
  if (in.bad()) throw Error(name + ": read error");
  if (lines_read.empty()) throw UsageError(name + ": no requests in the file");
  // The rest of the checks (objects, schedules, the ground) once the file is known to be within
  // the limit: a file far over it is refused as fast as it is read.
  for (auto& [spec, where] : lines_read) add_variations(reader.finish(std::move(spec), std::move(where)), out);
  return out;
}

CliRequest make_request(const RequestEntry& entry) {
  const RequestLine& line = *entry.line;
  const RequestSpec& s = line.spec;
  CliRequest r;
  r.id = entry.id();
  r.variation = entry.variation;
  r.name = entry.name;
  r.fps = s.fps;
  r.where = line.where;
  r.support = line.support;
  GenerateRequest& q = r.request;
  q.task = s.task;
  q.object = line.object;
  q.object_translation = s.object_translation;
  q.object_rotation = rotation_from_axis_angle(s.object_axis_angle);
  q.betas = s.betas;
  q.start_pose = *s.start_pose;
  q.start_translation = line.start_translation;
  q.seed = s.seed;
  q.stream = latent_stream(r.id, entry.variation);
  const ResolvedSegment a = resolve_segment(s.approach, s.fps, line.where + ": approach");
  const ResolvedSegment m = resolve_segment(s.manipulation, s.fps, line.where + ": manipulation");
  q.approach.tau = a.tau, q.approach.duration_seconds = a.seconds;
  q.manipulation.tau = m.tau, q.manipulation.duration_seconds = m.seconds;
  // The echo: the request in the reader's own keys, so that a line made of it (the .json
  // export's "request") gives the same motion bit for bit.
  const ResolvedRequest resolved{.id = r.id,
                                 .variation = entry.variation,
                                 .task = s.task,
                                 .start_translation = line.start_translation,
                                 .approach = &a,
                                 .manipulation = &m};
  r.understood = request_echo(s, resolved).dump();
  return r;
}

void apply_name_template(const std::string& name_template, std::vector<RequestEntry>& requests) {
  const std::string flag = "toho generate: --name '" + name_template + "'";
  for (auto& r : requests) {
    std::string name;
    for (size_t i = 0; i < name_template.size(); ++i) {
      if (name_template[i] != '{') {
        if (name_template[i] == '}') throw UsageError(flag + ": a '}' without '{'");
        name += name_template[i];
        continue;
      }
      const size_t close = name_template.find('}', i);
      if (close == std::string::npos) throw UsageError(flag + ": a '{' without '}'");
      const std::string field = name_template.substr(i + 1, close - i - 1);
      if (field == "id") {
        name += std::to_string(r.id());
      } else if (field == "variation") {
        name += std::to_string(r.variation);
      } else if (field == "task") {
        name += r.line->spec.task;
      } else if (field == "seed") {
        name += std::to_string(r.line->spec.seed);
      } else {
        throw UsageError(flag + ": {" + field + "} is not one of {id}, {variation}, {task}, {seed}");
      }
      i = close;
    }
    if (name.empty() || name.front() == '.' || name.find_first_of("/\\") != std::string::npos ||
        name.find('\0') != std::string::npos) {
      throw UsageError(flag + " gives '" + name + "', not a file name (empty, a leading '.', or a '/')");
    }
    r.name = std::move(name);
  }
}

void check_unique_names(const std::vector<RequestEntry>& requests) {
  std::map<std::string_view, const RequestEntry*> seen;
  for (const auto& r : requests) {
    const auto [it, fresh] = seen.emplace(r.name, &r);
    if (!fresh) {
      throw UsageError("toho generate: requests " + std::to_string(it->second->id()) + " (variation " +
                       std::to_string(it->second->variation) + ") and " + std::to_string(r.id()) + " (variation " +
                       std::to_string(r.variation) + ") would both be written as '" + r.name +
                       "': give each line its own id, or a --name with {id} and {variation}");
    }
  }
}

}  // namespace toho::cli
