// `toho generate`: the main job. With no arguments it runs on embedded defaults (the embedded
// default model, the procedural body standing on the ground, a built-in mug on a table ahead,
// the model's first task) and writes the motion as .glb, .npz and .json into ./toho-out.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/backend_choice.hpp"
#include "cli/commands.hpp"
#include "cli/generate_request.hpp"
#include "cli/option_reader.hpp"
#include "cli/out_folder_lock.hpp"
#include "cli/run_manifest.hpp"
#include "cli/start_pose_file.hpp"
#include "runtime/export/refinement_json.hpp"
#include "toho/motion_export.hpp"
#include "toho/toho.hpp"

namespace toho::cli {

const char* const kGenerateHelp =
    "usage: toho generate [options]\n"
    "  Generates human-object interactions (object sampler, goal net, inbetweening, object motion)\n"
    "  and writes each as .glb (skinned body + object, animated), .npz (AMASS style) and .json.\n"
    "  With no options: the embedded default model, the procedural body standing on the ground at\n"
    "  the origin facing +z, a built-in mug on a table 1.6 m ahead, the model's first task.\n"
    "\n"
    "  --model FILE          toho-weights model (default: the embedded default model; toho info --default)\n"
    "  --body FILE.npz       a SMPL-X model file (default: the procedural body); --gender names it in the npz\n"
    "  --task NAME           one of the model's tasks (default: the first)\n"
    "  --object NAME|FILE    a built-in object (mug, bottle, box, bowl, ball, crate) or an .obj/.ply mesh or point "
    "cloud\n"
    "  --object-scale S      multiplies every coordinate of the object (default 1; e.g. 0.001 for a mesh in mm)\n"
    "  --object-pose X,Y,Z[,RX,RY,RZ]  initial object translation (m) and axis-angle rotation (rad)\n"
    "                        (default -0.15,0.92,1.6: on a table 0.87 m high ahead, a little to the right)\n"
    "  --support auto|none   auto (default): the exported scene has a box under an object that starts at least\n"
    "                        2 cm above the floor (a table top 0.15 m wider than the object); none: no box\n"
    "  --betas B0,B1,...     up to 10 shape coefficients\n"
    "  --start-pose P|FILE   start pose: a preset, stand (default, arms down) or rest (T-pose), or a file:\n"
    "                        .npz (AMASS poses/trans, frame 0) or .json (pose_axis_angle or pose_6d, translation);\n"
    "                        without a translation the body stands on the ground (lowest vertex at y = 0)\n"
    "  --start-up auto|y|z   a .npz start pose's up axis (default auto: its up_axis key, else frame 0's body);\n"
    "                        a z-up file (AMASS) is turned to y up\n"
    "  --frames N[,M]        frames of the approach [and manipulation]\n"
    "  --fps F               frame rate for --frames, --duration and the exports (default 30)\n"
    "  --duration S[,T]      seconds of the approach [and manipulation] (default 3.15 each: the\n"
    "                        default model's training segments, 64 frames at 20 fps; 96 frames at 30 fps)\n"
    "  --tau SPEC[;SPEC]     τ schedules (uniform:N, dense-start:N:Q, dense-end:N:Q, speed:S@N, curve:..., list:..., "
    "duration:S@F)\n"
    "  --seed N              latent seed (default 0)\n"
    "  --temperature T       scales the latents (default 1)\n"
    "  --refine on|off       stage 5 (default on): feet planted and above the floor, the hand on the object and\n"
    "                        the object rigid in it, carried to stage 1's target (docs/REFINEMENT.md); off: the\n"
    "                        networks' motion as it is\n"
    "  --variations N        N motions per request, each from its own latent stream\n"
    "  --requests FILE.jsonl one request per line; its keys override the flags: id (default: the 0-based line\n"
    "                        number; latents are keyed by seed, id and variation), task, object, object_scale,\n"
    "                        object_translation, object_rotation, support, betas, start_pose, start_translation,\n"
    "                        seed, variations, variation, fps, frames, duration, approach_tau, manipulation_tau,\n"
    "                        approach_duration, manipulation_duration (a .json export's \"request\" is such a line)\n"
    "  --backend B           vulkan, cpu or auto (default: auto, a GPU if there is one, else cpu)\n"
    "  --device SELECTOR     Vulkan device index or name substring\n"
    "  --out DIR             output directory (default: toho-out)\n"
    "  --format LIST         any of glb,npz,json,amass (default: glb,npz,json); amass: NAME.amass.npz, the\n"
    "                        motion as AMASS's SMPL-X files hold it (z up, float64, 16 betas; docs/EXPORTS.md)\n"
    "  --force               overwrite existing outputs\n"
    "  --name TEMPLATE       output names from {id}, {variation}, {task}, {seed} (default request_{id}, and\n"
    "                        _v{variation} with --variations)\n"
    "  --shard K/N           only the requests whose id % N == K (docs/BATCH.md)\n"
    "  --resume              skip requests OUT/manifest.jsonl records as written (files present, same SHA-256)\n"
    "  --quiet               no progress line;  --json  print a JSON summary on stdout\n";

namespace {

struct Flags {
  std::string model, body, gender, requests_file, backend = "auto", device, out = "toho-out", name_template;
  bool glb = true, npz = true, json = true, amass = false, force = false, quiet = false, json_summary = false,
       resume = false;
  uint64_t shard = 0, shards = 1;  // --shard K/N: the requests whose id % N == K
  float temperature = 1.0f;
  bool refine = true;
  RequestDefaults defaults;
  std::optional<std::string> start_pose;  // --start-pose, loaded once the body is known
  std::vector<std::string> ignored;       // flags that do nothing here, each with why
};

uint64_t parse_count(const std::string& text, const std::string& flag, uint64_t max) {
  if (text.empty() || text.size() > 12 || text.find_first_not_of("0123456789") != std::string::npos ||
      std::stoull(text) > max) {
    throw UsageError(flag + " must be an integer in [0, " + std::to_string(max) + "], not '" + text + "'");
  }
  return std::stoull(text);
}

std::pair<std::string, std::string> split_two(const std::string& text, char separator) {
  const auto at = text.find(separator);
  if (at == std::string::npos) return {text, text};
  return {text.substr(0, at), text.substr(at + 1)};
}

Flags parse_flags(const std::vector<std::string>& args) {
  Flags f;
  std::optional<std::string> frames, duration, tau;
  OptionReader r("toho generate", args, " (see toho generate --help)");
  while (r.next()) {
    const std::string flag = "toho generate: " + r.arg();
    if (r.is("--model")) {
      f.model = r.value();
    } else if (r.is("--body")) {
      f.body = r.value();
    } else if (r.is("--gender")) {
      f.gender = r.value();
      if (f.gender != "neutral" && f.gender != "male" && f.gender != "female") {
        throw UsageError(flag + " must be neutral, male or female, not '" + f.gender + "'");
      }
    } else if (r.is("--task")) {
      f.defaults.task = r.value();
    } else if (r.is("--object")) {
      f.defaults.object = r.value();
    } else if (r.is("--object-scale")) {
      const std::string text = r.value();
      const auto v = parse_floats(text, flag, 1, 1);
      if (!is_object_scale(v[0])) throw UsageError(flag + " must be a positive finite number, not '" + text + "'");
      f.defaults.object_scale = v[0];
    } else if (r.is("--object-pose")) {
      const auto v = parse_floats(r.value(), flag, 3, 6);
      f.defaults.object_translation = {v[0], v[1], v[2]};
      if (v.size() > 3) {
        if (v.size() != 6) throw UsageError(flag + " takes 3 or 6 numbers");
        f.defaults.object_axis_angle = {v[3], v[4], v[5]};
        check_rotation_angle(f.defaults.object_axis_angle, flag);
      }
    } else if (r.is("--support")) {
      const std::string mode = r.value();
      if (mode != "auto" && mode != "none") throw UsageError(flag + " must be auto or none, not '" + mode + "'");
      f.defaults.support = mode == "auto";
    } else if (r.is("--betas")) {
      const auto v = parse_floats(r.value(), flag, 1, kBodyShapes);
      f.defaults.betas = {};
      std::copy(v.begin(), v.end(), f.defaults.betas.begin());
    } else if (r.is("--start-pose")) {
      f.start_pose = r.value();
    } else if (r.is("--start-up")) {
      f.defaults.start_up = r.value();
      if (!is_start_up(f.defaults.start_up))
        throw UsageError(flag + " must be auto, y or z, not '" + f.defaults.start_up + "'");
    } else if (r.is("--frames")) {
      frames = r.value();
    } else if (r.is("--fps")) {
      const auto v = parse_floats(r.value(), flag, 1, 1);
      if (!(v[0] > 0) || v[0] > 10000) throw UsageError(flag + " must be in (0, 10000]");
      f.defaults.fps = v[0];
    } else if (r.is("--duration")) {
      duration = r.value();
    } else if (r.is("--tau")) {
      tau = r.value();
    } else if (r.is("--seed")) {
      f.defaults.seed = parse_count(r.value(), flag, ~0ull >> 1);
    } else if (r.is("--refine")) {
      f.refine = r.on_off();
    } else if (r.is("--temperature")) {
      const auto v = parse_floats(r.value(), flag, 1, 1);
      if (!(v[0] >= 0 && v[0] <= kMaxTemperature)) {
        throw UsageError(flag + " must be in [0, " + std::to_string(static_cast<int>(kMaxTemperature)) + "]");
      }
      f.temperature = v[0];
    } else if (r.is("--variations")) {
      f.defaults.variations = static_cast<uint32_t>(parse_count(r.value(), flag, 10000));
      if (f.defaults.variations == 0) throw UsageError(flag + " must be at least 1");
    } else if (r.is("--requests")) {
      f.requests_file = r.value();
    } else if (r.is("--backend")) {
      f.backend = checked_backend_kind(r.value(), flag);
    } else if (r.is("--device")) {
      f.device = r.value();
    } else if (r.is("--out")) {
      f.out = r.value();
    } else if (r.is("--format")) {
      f.glb = f.npz = f.json = f.amass = false;
      std::stringstream stream(r.value());
      for (std::string item; std::getline(stream, item, ',');) {
        if (item == "glb")
          f.glb = true;
        else if (item == "npz")
          f.npz = true;
        else if (item == "json")
          f.json = true;
        else if (item == "amass")
          f.amass = true;
        else
          throw UsageError(flag + ": unknown format '" + item + "' (glb, npz, json, amass)");
      }
    } else if (r.is("--name")) {
      f.name_template = r.value();
    } else if (r.is("--shard")) {
      const auto [k, n] = split_two(r.value(), '/');
      f.shard = parse_count(k, flag, kMaxRequestId);
      f.shards = parse_count(n, flag, kMaxRequestId);
      if (f.shards == 0 || f.shard >= f.shards)
        throw UsageError(flag + " K/N needs 0 <= K < N, not '" + k + "/" + n + "'");
    } else if (r.is("--resume")) {
      f.resume = true;
    } else if (r.is("--force")) {
      f.force = true;
    } else if (r.is("--quiet")) {
      f.quiet = true;
    } else if (r.is("--json")) {
      f.json_summary = true;
    } else {
      r.unknown();
    }
  }
  // Schedules, resolved per request after its line's keys (resolve_segment): --tau wins; else
  // --frames and/or --duration at --fps; else 3.15 s per segment at --fps.
  RequestDefaults::Segment* segments[2] = {&f.defaults.approach, &f.defaults.manipulation};
  if (frames) {
    const auto [a, m] = split_two(*frames, ',');
    const std::string parts[2] = {a, m};
    for (int k = 0; k < 2; ++k) {
      const uint64_t n = parse_count(parts[k], "toho generate: --frames", max_tau_frames);
      if (n == 0) throw UsageError("toho generate: --frames must be at least 1");
      segments[k]->frames = static_cast<uint32_t>(n);
    }
  }
  if (duration) {
    const auto [a, m] = split_two(*duration, ',');
    const std::string parts[2] = {a, m};
    for (int k = 0; k < 2; ++k) {
      const double d = parse_floats(parts[k], "toho generate: --duration", 1, 1)[0];
      if (!(d > 0)) throw UsageError("toho generate: --duration must be > 0 seconds");
      segments[k]->duration = d;
    }
  }
  // What the other flags make moot, said rather than dropped silently.
  if (!f.gender.empty() && f.body.empty()) {
    f.ignored.push_back("--gender " + f.gender +
                        " is ignored: the procedural body (no --body) is neutral; --gender names a SMPL-X file's");
  }
  if (tau && frames) f.ignored.push_back("--frames is ignored: --tau gives the schedules");
  if (!f.device.empty() && f.backend == "cpu") f.ignored.push_back("--device is ignored with --backend cpu");
  const bool npz_start =
      f.start_pose && f.start_pose->size() > 4 && f.start_pose->compare(f.start_pose->size() - 4, 4, ".npz") == 0;
  if (f.defaults.start_up != "auto" && !npz_start && f.requests_file.empty()) {
    f.ignored.push_back("--start-up is ignored: it applies to a .npz --start-pose");
  }
  if (tau) {
    const auto [a, m] = split_two(*tau, ';');
    segments[0]->tau = a, segments[1]->tau = m;
  }
  return f;
}

}  // namespace

int generate_command(const std::vector<std::string>& args) {
  Flags f = parse_flags(args);
  for (const auto& w : f.ignored) std::cerr << "toho generate: warning: " << w << "\n";
  // The model when --model is not given: compiled into the library, so the main job needs no file.
  const Model model = f.model.empty() ? load_default_model() : load_model(f.model);
  const MotionModelInfo model_info{f.model.empty() ? std::string(default_model_name()) : f.model, f.model.empty(),
                                   model.manifest.provenance, model_fingerprint(model)};
  if (!f.quiet && !f.json_summary) {
    std::cerr << "toho generate: model: " << (f.model.empty() ? "the embedded default model " : "") << model_info.name
              << " (" << model.manifest.provenance << ")\n";
  }
  BodyModel loaded;
  if (!f.body.empty()) {
    loaded = load_smplx(f.body);
    if (!f.gender.empty()) loaded.gender = f.gender;
  }
  const BodyModel& body = f.body.empty() ? procedural_body() : loaded;
  f.defaults.start_body = &body;  // a z-up start pose's transl turns about its pelvis
  if (f.start_pose) {
    try {
      load_start_pose(*f.start_pose, f.defaults);
    } catch (const UsageError& e) {
      throw UsageError("toho generate: --start-pose: " + std::string(e.what()));
    }
  }
  const uint64_t max_requests = kMaxRequestsPerRun * f.shards;
  std::vector<CliRequest> all = build_requests(f.defaults, f.requests_file, model.manifest, body, max_requests);
  if (!f.name_template.empty()) apply_name_template(f.name_template, all);
  check_unique_names(all);

  // This shard's requests, less those a resumed run finished.
  std::vector<std::string> formats;
  if (f.glb) formats.push_back("glb");
  if (f.npz) formats.push_back("npz");
  if (f.json) formats.push_back("json");
  if (f.amass) formats.push_back("amass.npz");
  std::filesystem::create_directories(f.out);
  const OutFolderLock lock(f.out, f.shard, f.shards);
  const bool manifest_existed = std::filesystem::exists(std::filesystem::path(f.out) / "manifest.jsonl");
  const RunManifest manifest(f.out);
  const std::set<std::string> done = f.resume ? manifest.completed() : std::set<std::string>();
  std::vector<CliRequest> requests;
  size_t skipped = 0;
  for (auto& r : all) {
    if (r.id % f.shards != f.shard) continue;
    if (done.count(r.name) != 0) {
      ++skipped;
      continue;
    }
    requests.push_back(std::move(r));
  }
  all.clear();
  // Outputs: refuse to overwrite before any work is done (a resumed run redoes unfinished ones).
  for (const auto& r : requests) {
    for (const auto& ext : formats) {
      refuse_overwrite("toho generate", std::filesystem::path(f.out) / (r.name + "." + ext), f.force || f.resume);
    }
  }

  ChosenBackend chosen = choose_backend(f.backend, f.device);
  Backend* backend = chosen.backend.get();
  const bool log = !f.quiet && !f.json_summary;
  if (log) std::cerr << "toho generate: " << chosen.note << "\n";
  if (log && (f.shards > 1 || f.resume)) {
    std::cerr << "toho generate: " << requests.size() << " requests to run"
              << (f.shards > 1 ? " in shard " + std::to_string(f.shard) + "/" + std::to_string(f.shards) : "")
              << (f.resume ? ", " + std::to_string(skipped) + " already written" : "") << "\n";
  }

  const Generator generator(*backend, model, body);
  std::vector<GenerateRequest> batch;
  batch.reserve(requests.size());
  for (auto& r : requests) batch.push_back(std::move(r.request));  // held once: the exports read batch[i]
  GenerateOptions options;
  options.temperature = f.temperature;
  options.refine = f.refine;
  const bool progress = log && ::isatty(STDERR_FILENO);
  const auto start = std::chrono::steady_clock::now();
  nlohmann::json summary = {
      {"model", {{"name", model_info.name}, {"embedded", model_info.embedded}, {"provenance", model_info.provenance}}},
      {"backend", backend->name()},
      {"outputs", nlohmann::json::array()}};
  if (f.resume) summary["skipped"] = skipped;
  // Kept for the --json summary only: a long run without it holds no per-request record.
  std::vector<nlohmann::json> entries(f.json_summary ? requests.size() : 0);
  size_t written = 0, failed = 0;
  double write_seconds = 0;  // writing and hashing the files, all requests
  uint64_t frames = 0;
  // Each motion is written as soon as its chunk is read back, while the next chunk runs; a
  // request that fails (its checks, or an export) is recorded and the others go on.
  options.on_motion = [&](size_t i, GeneratedMotion&& g) {
    const auto request_start = std::chrono::steady_clock::now();
    const CliRequest& r = requests[i];
    const GenerateRequest& q = batch[i];
    nlohmann::json entry = {
        {"id", r.id}, {"variation", r.variation}, {"name", r.name}, {"where", r.where}, {"frames", g.frames}};
    if (g.refinement) entry["refinement"] = exports::refinement_json(*g.refinement);
    for (const auto& w : g.warnings) {
      entry["warnings"].push_back(w);
      if (!f.json_summary) std::cerr << "toho generate: warning: " << w << "\n";
    }
    std::vector<std::filesystem::path> paths;
    try {
      if (!g.error.empty()) throw Error(g.error);
      const MotionExportInput input{&g,     &body,      q.betas,   q.object.get(),
                                    r.name, model_info, r.support, {&q, r.understood}};
      for (const auto& ext : formats) {
        const auto path = std::filesystem::path(f.out) / (r.name + "." + ext);
        if (ext == "glb") write_glb(path, input);
        if (ext == "npz") write_amass_npz(path, input, r.fps);
        if (ext == "amass.npz") write_amass_exact_npz(path, input, r.fps);
        if (ext == "json") write_motion_json(path, input, r.fps, r.understood);
        paths.push_back(path);
        entry["files"].push_back(path.string());
        entry["sha256"][path.filename().string()] = file_sha256(path);
        if (!f.json_summary && !f.quiet) std::cout << "wrote " << path.string() << "\n";
      }
      ++written;
      frames += g.frames;
    } catch (const Error& e) {
      // Nothing half-made is left: the request's files written so far go too.
      for (const auto& path : paths) std::filesystem::remove(path);
      entry.erase("files");
      entry.erase("sha256");
      entry["error"] = e.what();
      ++failed;
      if (!f.json_summary) std::cerr << "toho generate: error: " << r.where << ": " << e.what() << "\n";
    }
    entry["seconds"] = std::chrono::duration<double>(std::chrono::steady_clock::now() - request_start).count();
    write_seconds += entry["seconds"].get<double>();
    manifest.append(entry);
    if (f.json_summary) entries[i] = std::move(entry);
    if (progress) {
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      const size_t handled = written + failed;
      const double left = seconds * static_cast<double>(requests.size() - handled) / static_cast<double>(handled);
      std::fprintf(stderr, "\rtoho generate: %zu/%zu requests written, %.0f frames/s, %.0f s left   ", handled,
                   requests.size(), static_cast<double>(frames) / std::max(seconds, 1e-9), left);
      std::fflush(stderr);
    }
  };
  GenerateStats stats;
  generator.generate(batch, options, &stats);
  if (progress) std::fprintf(stderr, "\n");
  // A run that wrote nothing leaves nothing: its manifest held only its failures, which were
  // printed (and are in the --json summary).
  if (written == 0 && !manifest_existed) std::filesystem::remove(manifest.path());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  summary["seconds"] = seconds;
  summary["write_seconds"] = write_seconds;
  for (auto& e : entries) summary["outputs"].push_back(std::move(e));
  if (f.json_summary) std::cout << summary.dump(2) << "\n";
  if (log) {
    std::cout << "toho generate: " << written << " of " << requests.size() << " requests in " << seconds << " s\n";
  }
  return failed > 0 ? 1 : 0;
}

}  // namespace toho::cli
