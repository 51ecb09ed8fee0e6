// `toho upsample`: a motion toho made, at another frame rate or τ schedule. Stages 3 and 4 run
// again from the keyframes the .npz export keeps (its source_* keys), so every frame at a time
// the input had comes back bit for bit and the new frames are the same continuous motion.
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "cli/backend_choice.hpp"
#include "cli/commands.hpp"
#include "cli/option_reader.hpp"
#include "cli/request_set.hpp"
#include "toho/toho.hpp"
#include "weights_format/bounded_json.hpp"

namespace toho::cli {

const char* const kUpsampleHelp =
    "usage: toho upsample MOTION.npz (--fps F | --tau SPEC[;SPEC]) --out FILE [--out FILE ...] [options]\n"
    "  The same motion at another frame rate or τ schedule: the segments' motion functions are\n"
    "  made again from the keyframes MOTION.npz keeps (toho generate's .npz export), then evaluated\n"
    "  at the new τ. Frames at times the input had are bit-identical to the input's.\n"
    "\n"
    "  --fps F               the new frame rate: a whole multiple k of the input's keeps every input\n"
    "                        frame and puts k - 1 between each pair; any other rate samples each\n"
    "                        segment's duration at F (round(duration * F) + 1 frames)\n"
    "  --tau SPEC[;SPEC]     the approach's [and manipulation's] τ schedule (see toho generate --help)\n"
    "  --out FILE            .glb, .npz, .amass.npz (AMASS's conventions: z up, float64) or .json, by its\n"
    "                        extension (repeat for several)\n"
    "  --model FILE          the model that made the motion (default: the embedded default model);\n"
    "                        checked against the file's source_model_fingerprint\n"
    "  --body FILE.npz       the SMPL-X body it was made with (default: the procedural body)\n"
    "  --object NAME|FILE    the object, for the .glb (default: the one the request named)\n"
    "  --backend B           vulkan, cpu or auto (default auto);  --device SELECTOR\n"
    "  --refine on|off       stage 5 (docs/REFINEMENT.md; default: as the input was made, so that its\n"
    "                        frames come back bit for bit)\n"
    "  --force               overwrite existing outputs\n"
    "  --quiet               no log;  --json  print a JSON summary on stdout\n";

namespace {

struct Flags {
  std::string input, model, body, object, tau, backend = "auto", device;
  double fps = 0;
  std::vector<std::filesystem::path> outputs;
  bool force = false, quiet = false, json_summary = false;
  std::optional<bool> refine;  // default: as the input was made (source_refined)
};

Flags parse_flags(const std::vector<std::string>& args) {
  Flags f;
  OptionReader r("toho upsample", args, " (see toho upsample --help)");
  while (r.next()) {
    const std::string flag = "toho upsample: " + r.arg();
    if (r.is("--fps")) {
      const std::vector<float> v = parse_floats(r.value(), flag, 1, 1);
      f.fps = v[0];
      if (!(f.fps > 0) || f.fps > 10000) throw UsageError(flag + " must be in (0, 10000]");
    } else if (r.is("--tau")) {
      f.tau = r.value();
    } else if (r.is("--out")) {
      const std::filesystem::path out = r.value();
      const std::string ext = out.extension().string();
      if (ext != ".glb" && ext != ".npz" && ext != ".json") {
        throw UsageError(flag + ": '" + out.string() + "' must end in .glb, .npz or .json (the format)");
      }
      f.outputs.push_back(out);
    } else if (r.is("--model")) {
      f.model = r.value();
    } else if (r.is("--body")) {
      f.body = r.value();
    } else if (r.is("--object")) {
      f.object = r.value();
    } else if (r.is("--backend")) {
      f.backend = checked_backend_kind(r.value(), flag);
    } else if (r.is("--device")) {
      f.device = r.value();
    } else if (r.is("--refine")) {
      f.refine = r.on_off();
    } else if (r.is("--force")) {
      f.force = true;
    } else if (r.is("--quiet")) {
      f.quiet = true;
    } else if (r.is("--json")) {
      f.json_summary = true;
    } else if (!r.take_positional(f.input)) {
      throw UsageError("toho upsample: one motion at a time; '" + f.input + "' and '" + r.arg() + "' given");
    }
  }
  if (f.input.empty()) throw UsageError("toho upsample: which motion? give MOTION.npz (see toho upsample --help)");
  if ((f.fps > 0) == !f.tau.empty()) throw UsageError("toho upsample: give one of --fps F and --tau SPEC");
  if (f.outputs.empty()) throw UsageError("toho upsample: give at least one --out FILE (.glb, .npz or .json)");
  for (const auto& out : f.outputs) refuse_overwrite("toho upsample", out, f.force);
  return f;
}

// The request's object and support, as toho generate named them (source_request), unless
// --object says otherwise.
struct SceneObject {
  std::shared_ptr<const ObjectShape> shape;
  std::string source;
  float scale = 1.0f;
  bool support = true;
};

SceneObject scene_object(const Flags& f, const nlohmann::json& request) {
  SceneObject o;
  if (request.contains("object") && request["object"].is_string()) o.source = request["object"];
  if (request.contains("object_scale") && request["object_scale"].is_number()) o.scale = request["object_scale"];
  if (request.contains("support") && request["support"].is_string()) o.support = request["support"] == "auto";
  if (!f.object.empty()) {
    o.source = f.object;
  }
  if (o.source.empty()) {
    throw UsageError("toho upsample: " + f.input +
                     " does not name its object (no source_request): pass --object NAME|FILE");
  }
  try {
    o.shape = load_object_source(o.source, o.scale);
  } catch (const Error& e) {
    throw UsageError("toho upsample: the motion's object '" + o.source + "' cannot be loaded (" + e.what() +
                     "); pass --object NAME|FILE");
  }
  return o;
}

}  // namespace

int upsample_command(const std::vector<std::string>& args) {
  const Flags f = parse_flags(args);
  MotionSourceFile source = read_motion_source(f.input);
  const Model model = f.model.empty() ? load_default_model() : load_model(f.model);
  const std::string fingerprint = model_fingerprint(model);
  const std::string model_name = f.model.empty() ? std::string(default_model_name()) : f.model;
  if (fingerprint != source.model_fingerprint) {
    throw UsageError("toho upsample: " + f.input + " was made by the model '" + source.model_name + "' (fingerprint " +
                     source.model_fingerprint + "), not by " +
                     (f.model.empty() ? "the embedded default model '" : "'") + model_name + "' (" + fingerprint +
                     "): pass --model with the file that made it");
  }
  BodyModel loaded;
  if (!f.body.empty()) {
    loaded = load_smplx(f.body);
  } else if (source.body_name != "procedural") {
    throw UsageError("toho upsample: " + f.input + " was made with the body '" + source.body_name +
                     "': pass --body with that SMPL-X file");
  }
  const BodyModel& body = f.body.empty() ? procedural_body() : loaded;
  // The request as toho generate understood it (an object; empty when the file has none), read once.
  nlohmann::json request = source.request_json.empty()
                               ? nlohmann::json::object()
                               : weights::parse_bounded_json(source.request_json, f.input + ": source_request");
  if (!request.is_object()) request = nlohmann::json::object();
  const SceneObject object = scene_object(f, request);

  GenerateRequest& q = source.request;
  q.object = object.shape;
  double frame_rate = source.frame_rate;
  if (f.fps > 0) {
    q.approach.tau = resampled_tau(source.tau[0], source.frame_rate, q.approach.duration_seconds, f.fps);
    q.manipulation.tau = resampled_tau(source.tau[1], source.frame_rate, q.manipulation.duration_seconds, f.fps);
    frame_rate = f.fps;
  } else {
    const auto split = f.tau.find(';');
    const std::string a = f.tau.substr(0, split), m = split == std::string::npos ? a : f.tau.substr(split + 1);
    try {
      q.approach.tau = parse_tau_spec(a);
      q.manipulation.tau = parse_tau_spec(m);
    } catch (const Error& e) {
      throw UsageError(std::string("toho upsample: --tau: ") + e.what());
    }
  }

  ChosenBackend chosen = choose_backend(f.backend, f.device);
  const bool log = !f.quiet && !f.json_summary;
  if (log) std::cerr << "toho upsample: " << chosen.note << "\n";
  const Generator generator(*chosen.backend, model, body);
  GenerateStats stats;
  GenerateOptions options;
  options.refine = f.refine.value_or(source.refined);
  const std::vector<GeneratedMotion> motions = generator.generate(std::span(&q, 1), options, &stats);
  const GeneratedMotion& g = motions[0];
  if (!g.error.empty()) throw Error("toho upsample: " + f.input + ": " + g.error);

  request["upsampled"] = {{"from", f.input}, {"frames_before", source.frames}, {"frames", g.frames}};
  if (f.fps > 0) request["upsampled"]["fps"] = f.fps;
  if (!f.tau.empty()) request["upsampled"]["tau"] = f.tau;
  std::optional<SupportBox> support;
  if (object.support) support = support_under(*object.shape, q.object_rotation, q.object_translation);
  const std::string stem = std::filesystem::path(f.input).stem().string();
  const MotionExportInput input{&g,      &body,
                                q.betas, object.shape.get(),
                                stem,    {model_name, f.model.empty(), model.manifest.provenance, fingerprint},
                                support, {&q, source.request_json}};
  nlohmann::json summary = {{"input", f.input},         {"frames_before", source.frames},
                            {"frames", g.frames},       {"backend", chosen.backend->name()},
                            {"seconds", stats.seconds}, {"files", nlohmann::json::array()}};
  for (const auto& w : g.warnings) {
    summary["warnings"].push_back(w);
    if (log) std::cerr << "toho upsample: warning: " << w << "\n";
  }
  for (const auto& out : f.outputs) {
    if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
    const std::string ext = out.extension().string();
    if (ext == ".glb") write_glb(out, input);
    const bool exact = out.stem().extension() == ".amass";
    if (ext == ".npz" && exact) write_amass_exact_npz(out, input, frame_rate);
    if (ext == ".npz" && !exact) write_amass_npz(out, input, frame_rate);
    if (ext == ".json") write_motion_json(out, input, frame_rate, request.dump());
    summary["files"].push_back(out.string());
    if (log) std::cout << "wrote " << out.string() << "\n";
  }
  if (f.json_summary) std::cout << summary.dump(2) << "\n";
  if (log) {
    std::cout << "toho upsample: " << source.frames << " frames -> " << g.frames << " in " << stats.seconds << " s\n";
  }
  return 0;
}

}  // namespace toho::cli
