// `toho generate`: the main job. With no arguments it runs on embedded defaults (the embedded
// default model, the procedural body standing on the ground, a built-in mug on a table ahead,
// the model's first task) and writes the motion as .glb, .npz and .json into ./toho-out.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/backend_choice.hpp"
#include "cli/commands.hpp"
#include "cli/option_reader.hpp"
#include "cli/out_folder_lock.hpp"
#include "cli/request_fields.hpp"
#include "cli/request_set.hpp"
#include "cli/run_manifest.hpp"
#include "cli/start_pose.hpp"
#include "cli/write_pool.hpp"
#include "runtime/export/refinement_json.hpp"
#include "toho/motion_export.hpp"
#include "toho/toho.hpp"

namespace toho::cli {

namespace {

std::string generate_help() {
  return std::string(
             "usage: toho generate [options]\n"
             "  Generates human-object interactions (object sampler, goal net, inbetweening, object motion,\n"
             "  refinement) and writes each as .glb (skinned body + object, animated), .npz (AMASS style) and\n"
             "  .json. With no options: the embedded default model, the procedural body standing on the ground at\n"
             "  the origin facing +z, a built-in mug on a table 1.6 m ahead, the model's first task.\n"
             "\n"
             "request options (each sets a requests-file key, listed below):\n") +
         request_flags_help() +
         "\n"
         "run options:\n"
         "  --model FILE            toho-weights model (default: the embedded default model; toho info --default)\n"
         "  --body FILE.npz         a SMPL-X model file (default: the procedural body); --gender names it in the npz\n"
         "  --temperature T         scales the latents (default 1)\n"
         "  --refine on|off         stage 5 (default on): feet planted and above the floor, the hand on the object\n"
         "                          and the object rigid in it, carried to stage 1's target (docs/REFINEMENT.md)\n"
         "  --requests FILE.jsonl   one request per line (- reads standard input); its keys override the flags\n"
         "  --backend B             vulkan, cpu or auto (default: auto, a GPU if there is one, else cpu)\n"
         "  --device SELECTOR       Vulkan device index or name substring\n"
         "  --out DIR               output directory (default: toho-out)\n"
         "  --format LIST           any of glb,npz,json,amass (default: glb,npz,json); amass: NAME.amass.npz, the\n"
         "                          motion as AMASS's SMPL-X files hold it (z up, float64, 16 betas; docs/EXPORTS.md)\n"
         "  --force                 overwrite existing outputs\n"
         "  --name TEMPLATE         output names from {id}, {variation}, {task}, {seed} (default request_{id}, and\n"
         "                          _v{variation} with variations)\n"
         "  --shard K/N             only the requests whose id % N == K (docs/BATCH.md)\n"
         "  --resume                skip requests OUT/manifest.jsonl records as written (files present, same SHA-256)\n"
         "  --writers N             threads writing files while the next requests generate (default: twice the\n"
         "                          hardware threads, 2 to 8: a writer waits on fsync about half its time)\n"
         "  --chunk-frames N        frames generated per step (default 1536 on cpu, 16384 on vulkan): more is\n"
         "                          faster on a GPU, less holds less memory\n"
         "  --quiet                 no progress line;  --json  print a JSON summary on stdout\n"
         "\n"
         "requests-file keys (one JSON object per line; a .json export's \"request\" is such a line, and gives the\n"
         "same motion bit for bit):\n" +
         request_keys_help() +
         "\n"
         "exit status: 0 every request written; 1 a request failed (named on stderr and in OUT/manifest.jsonl; the\n"
         "others are written) or a file could not be read; 2 bad usage (a flag, a requests line or key; nothing is\n"
         "written)\n";
}

}  // namespace

const char* const kGenerateHelp = [] {
  static const std::string text = generate_help();
  return text.c_str();
}();

namespace {

struct Flags {
  std::string model, body, gender, requests_file, backend = "auto", device, out = "toho-out", name_template;
  bool glb = true, npz = true, json = true, amass = false, force = false, quiet = false, json_summary = false,
       resume = false;
  uint64_t shard = 0, shards = 1;  // --shard K/N: the requests whose id % N == K
  float temperature = 1.0f;
  bool refine = true;
  unsigned writers = WritePool::default_threads();
  std::optional<uint64_t> chunk_frames;  // none: by backend (kCpuChunkFrames, kStreamChunkFrames)
  RequestFlags request;                  // applied over RequestSpec's defaults once the body is known
  std::vector<std::string> ignored;      // flags that do nothing here, each with why
};

// Two chunks are in memory at once (one generating, one read back), about 5.5 MB a request of
// 191 frames on the cpu backend: 1536 frames (6 such requests) keeps a run of any length within
// 1.3x of a 10-request run's peak, for 10% less throughput than 2048 (docs/BATCH.md, "Memory").
constexpr uint64_t kCpuChunkFrames = 1536;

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
  bool frames = false, tau = false, start_up = false;
  std::string start_pose;
  OptionReader r("toho generate", args, " (see toho generate --help)");
  while (r.next()) {
    const std::string flag = "toho generate: " + r.arg();
    if (const RequestField* field = request_field_for_flag(r.arg())) {
      const std::string& text = r.value();
      f.request.take(*field, text, "toho generate");
      frames = frames || r.is("--frames");
      tau = tau || r.is("--tau");
      start_up = start_up || r.is("--start-up");
      if (r.is("--start-pose")) start_pose = text;
    } else if (r.is("--model")) {
      f.model = r.value();
    } else if (r.is("--body")) {
      f.body = r.value();
    } else if (r.is("--gender")) {
      f.gender = r.value();
      if (f.gender != "neutral" && f.gender != "male" && f.gender != "female") {
        throw UsageError(flag + " must be neutral, male or female, not '" + f.gender + "'");
      }
    } else if (r.is("--refine")) {
      f.refine = r.on_off();
    } else if (r.is("--temperature")) {
      const std::string text = r.value();
      char* end = nullptr;
      const double t = std::strtod(text.c_str(), &end);
      if (text.empty() || *end != '\0' || !(t >= 0 && t <= kMaxTemperature)) {
        throw UsageError(flag + " must be in [0, " + std::to_string(static_cast<int>(kMaxTemperature)) + "], not '" +
                         text + "'");
      }
      f.temperature = static_cast<float>(t);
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
    } else if (r.is("--writers")) {
      f.writers = static_cast<unsigned>(parse_count(r.value(), flag, 64));
      if (f.writers == 0) throw UsageError(flag + " must be at least 1");
    } else if (r.is("--chunk-frames")) {
      f.chunk_frames = parse_count(r.value(), flag, 1u << 24);
      if (*f.chunk_frames == 0) throw UsageError(flag + " must be at least 1");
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
  // What the other flags make moot, said rather than dropped silently.
  if (!f.gender.empty() && f.body.empty()) {
    f.ignored.push_back("--gender " + f.gender +
                        " is ignored: the procedural body (no --body) is neutral; --gender names a SMPL-X file's");
  }
  if (frames && tau) f.ignored.push_back("--frames is ignored: --tau gives the schedules");
  if (!f.device.empty() && f.backend == "cpu") f.ignored.push_back("--device is ignored with --backend cpu");
  if (start_up && !is_npz_start_pose(start_pose) && f.requests_file.empty()) {
    f.ignored.push_back("--start-up is ignored: it applies to a .npz --start-pose");
  }
  return f;
}

// What every write job shares: the run's settings, counters and outputs. Jobs run on the
// WritePool's threads, so everything that changes is under `mutex`.
struct RunOutputs {
  const Flags& flags;
  const BodyModel& body;
  const MotionModelInfo& model;
  const RunManifest& manifest;
  std::vector<std::string> formats;
  size_t total = 0;
  bool progress = false;
  std::chrono::steady_clock::time_point start;

  std::mutex mutex;
  size_t written = 0, failed = 0;
  uint64_t frames = 0;
  double write_seconds = 0;       // writing and hashing the files, all requests, all threads
  double write_wait_seconds = 0;  // what generation waited for the writers (WritePool::waited_seconds)
  // For the --json summary only, each as one line of JSON (a tenth of an nlohmann tree's
  // memory); a long run without --json keeps none (manifest.jsonl has them).
  std::vector<std::string> entries;
};

// Writes one request's files, hashes them and appends its manifest line; a failure is the
// request's own (recorded, its files removed), and the others go on.
void write_request(RunOutputs& run, size_t index, const CliRequest& r, const GeneratedMotion& g) {
  const Flags& f = run.flags;
  const auto request_start = std::chrono::steady_clock::now();
  nlohmann::json entry = {
      {"id", r.id}, {"variation", r.variation}, {"name", r.name}, {"where", r.where}, {"frames", g.frames}};
  if (g.refinement) entry["refinement"] = exports::refinement_json(*g.refinement);
  for (const auto& w : g.warnings) entry["warnings"].push_back(w);
  std::vector<std::filesystem::path> paths;
  std::string error;
  try {
    if (!g.error.empty()) throw Error(g.error);
    const MotionExportInput input{&g,     &run.body, r.request.betas, r.request.object.get(),
                                  r.name, run.model, r.support,       {&r.request, r.understood}};
    for (const auto& ext : run.formats) {
      const auto path = std::filesystem::path(f.out) / (r.name + "." + ext);
      if (ext == "glb") write_glb(path, input);
      if (ext == "npz") write_amass_npz(path, input, r.fps);
      if (ext == "amass.npz") write_amass_exact_npz(path, input, r.fps);
      if (ext == "json") write_motion_json(path, input, r.fps, r.understood);
      paths.push_back(path);
      entry["files"].push_back(path.string());
      entry["sha256"][path.filename().string()] = file_sha256(path);
    }
  } catch (const Error& e) {
    // Nothing half-made is left: the request's files written so far go too.
    for (const auto& path : paths) std::filesystem::remove(path);
    paths.clear();
    entry.erase("files");
    entry.erase("sha256");
    entry["error"] = e.what();
    error = e.what();
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - request_start).count();
  entry["seconds"] = seconds;
  run.manifest.append(entry);

  std::lock_guard lock(run.mutex);
  run.write_seconds += seconds;
  if (error.empty()) {
    ++run.written;
    run.frames += g.frames;
  } else {
    ++run.failed;
  }
  if (!f.json_summary) {
    for (const auto& w : g.warnings) std::cerr << "toho generate: warning: " << w << "\n";
    if (!error.empty()) std::cerr << "toho generate: error: " << r.where << ": " << error << "\n";
    if (!f.quiet) {
      for (const auto& path : paths) std::cout << "wrote " << path.string() << "\n";
    }
  }
  if (f.json_summary) run.entries[index] = entry.dump();
  if (run.progress) {
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count();
    const size_t handled = run.written + run.failed;
    const double left = elapsed * static_cast<double>(run.total - handled) / static_cast<double>(handled);
    std::fprintf(stderr, "\rtoho generate: %zu/%zu requests written, %.0f frames/s, %.0f s left   ", handled, run.total,
                 static_cast<double>(run.frames) / std::max(elapsed, 1e-9), left);
    std::fflush(stderr);
  }
}

// A window of the run's requests, made whole when it comes up; the write jobs share it, so it
// is freed when its last file is written.
struct Window {
  size_t first = 0;  // the index of its first request in the run
  std::vector<CliRequest> requests;
  std::vector<GenerateRequest> batch;  // the Generator's view: moved out of requests
};

}  // namespace

int generate_command(const std::vector<std::string>& args) {
  const Flags f = parse_flags(args);
  for (const auto& w : f.ignored) std::cerr << "toho generate: warning: " << w << "\n";
  // The model when --model is not given: compiled into the library, so the main job needs no file.
  const Model model = f.model.empty() ? load_default_model() : load_model(f.model);
  const MotionModelInfo model_info{f.model.empty() ? std::string(default_model_name()) : f.model, f.model.empty(),
                                   model.manifest.provenance, model_fingerprint(model)};
  BodyModel loaded;
  if (!f.body.empty()) {
    loaded = load_smplx(f.body);
    if (!f.gender.empty()) loaded.gender = f.gender;
  }
  const BodyModel& body = f.body.empty() ? procedural_body() : loaded;
  // The request flags over the defaults, then the lines over them: a z-up start pose is turned
  // about the body's pelvis, so the body comes first.
  StartPoses poses(body);
  RequestSpec defaults;
  f.request.apply(defaults, poses);
  const uint64_t max_requests = kMaxRequestsPerRun * f.shards;
  std::vector<RequestEntry> all = read_requests(defaults, f.requests_file, model.manifest, body, max_requests, poses);
  if (!f.quiet && !f.json_summary) {
    std::cerr << "toho generate: model: " << (f.model.empty() ? "the embedded default model " : "") << model_info.name
              << " (" << model.manifest.provenance << ")\n";
  }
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
  std::vector<RequestEntry> requests;
  size_t skipped = 0;
  for (auto& r : all) {
    if (r.id() % f.shards != f.shard) continue;
    if (done.count(r.name) != 0) {
      ++skipped;
      continue;
    }
    requests.push_back(std::move(r));
  }
  all = {};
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
  const uint64_t chunk_frames =
      f.chunk_frames.value_or(backend->kind() == BackendKind::cpu ? kCpuChunkFrames : kStreamChunkFrames);
  RunOutputs run{.flags = f, .body = body, .model = model_info, .manifest = manifest, .formats = formats};
  run.total = requests.size();
  run.progress = log && ::isatty(STDERR_FILENO);
  run.start = std::chrono::steady_clock::now();
  run.entries.resize(f.json_summary ? requests.size() : 0);
  GenerateStats stats;
  {
    // A write job holds a motion (about 1 MB at 191 frames): the queue holds two per writer,
    // enough that generation rarely waits (one per writer: a third of the wall time waited).
    WritePool writers(f.writers, 2 * size_t{f.writers});
    GenerateOptions options;
    options.temperature = f.temperature;
    options.refine = f.refine;
    // Windows of about four chunks: the Generator overlaps a chunk's device work with the last
    // one's read back within a window.
    const uint64_t window_frames = 4 * chunk_frames;
    for (size_t first = 0; first < requests.size();) {
      auto window = std::make_shared<Window>();
      window->first = first;
      uint64_t frames = 0, most = 1;
      while (first < requests.size() && (window->requests.empty() || frames < window_frames)) {
        window->requests.push_back(make_request(requests[first++]));
        const GenerateRequest& q = window->requests.back().request;
        const uint64_t request_frames = q.approach.tau.size() + q.manipulation.tau.size();
        frames += request_frames;
        most = std::max(most, request_frames);
      }
      for (auto& r : window->requests) window->batch.push_back(r.request);
      options.max_chunk_requests = static_cast<uint32_t>(std::max<uint64_t>(1, chunk_frames / most));
      options.on_motion = [&, window](size_t i, GeneratedMotion&& g) {
        auto motion = std::make_shared<GeneratedMotion>(std::move(g));
        writers.submit(
            [&run, window, i, motion] { write_request(run, window->first + i, window->requests[i], *motion); });
      };
      GenerateStats window_stats;
      generator.generate(window->batch, options, &window_stats);
      stats.chunks += window_stats.chunks;
    }
    writers.finish();
    run.write_wait_seconds = writers.waited_seconds();
  }
  if (run.progress) std::fprintf(stderr, "\n");
  // A run that wrote nothing leaves nothing: its manifest held only its failures, which were
  // printed (and are in the --json summary).
  if (run.written == 0 && !manifest_existed) std::filesystem::remove(manifest.path());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - run.start).count();
  if (f.json_summary) {
    nlohmann::json summary = {
        {"model",
         {{"name", model_info.name}, {"embedded", model_info.embedded}, {"provenance", model_info.provenance}}},
        {"backend", backend->name()},
        {"seconds", seconds},
        {"write_seconds", run.write_seconds},
        {"write_wait_seconds", run.write_wait_seconds},
        {"writers", f.writers},
        {"chunks", stats.chunks}};
    if (f.resume) summary["skipped"] = skipped;
    // The outputs spliced in as they were kept, one line each, rather than parsed back.
    std::string text = summary.dump(2);
    text.resize(text.find_last_not_of(" \n", text.rfind('}') - 1) + 1);
    text += ",\n  \"outputs\": [";
    for (size_t i = 0; i < run.entries.size(); ++i) text += (i == 0 ? "\n    " : ",\n    ") + run.entries[i];
    text += run.entries.empty() ? "]\n}" : "\n  ]\n}";
    std::cout << text << "\n";
  }
  if (log) {
    std::cout << "toho generate: " << run.written << " of " << requests.size() << " requests in " << seconds << " s\n";
  }
  return run.failed > 0 ? 1 : 0;
}

}  // namespace toho::cli
