#include <pybind11/stl.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "python/bindings/arrays.hpp"
#include "python/bindings/bindings.hpp"
#include "python/bindings/generator_types.hpp"
#include "toho/body_pose.hpp"
#include "toho/error.hpp"
#include "toho/tau_schedule.hpp"

namespace toho::python {

namespace {

constexpr double kDefaultSegmentSeconds = 3.15;  // `toho generate`'s: the default model's training segments

std::vector<float> pose_6d_of(const Matrix3* rotations, size_t joints) {
  std::vector<float> pose;
  for (size_t j = 0; j < joints; ++j) {
    const auto r6 = rot6d_from_rotation(rotations[j]);
    pose.insert(pose.end(), r6.begin(), r6.end());
  }
  return pose;
}

std::vector<float> start_pose_argument(const py::handle& value) {
  if (py::isinstance<py::str>(value)) {
    const std::vector<float> r = preset_pose(value.cast<std::string>());
    return pose_6d_of(reinterpret_cast<const Matrix3*>(r.data()), kBodyJoints);
  }
  const std::vector<float> v = float_values(value, "start_pose");
  if (v.size() == 6 * kBodyJoints) return v;
  if (v.size() == 9 * kBodyJoints) return pose_6d_of(reinterpret_cast<const Matrix3*>(v.data()), kBodyJoints);
  throw Error("start_pose has " + std::to_string(v.size()) +
              " values, expected (55, 6) 6D rows, (55, 3, 3) rotations or a preset name ('stand', 'rest')");
}

std::shared_ptr<ObjectShape> object_argument(const py::handle& value) {
  if (value.is_none()) return nullptr;
  if (py::isinstance<ObjectShape>(value)) return value.cast<std::shared_ptr<ObjectShape>>();
  const std::string source = path_text(value);
  const auto names = builtin_object_names();
  if (std::find(names.begin(), names.end(), source) != names.end()) {
    // Sampled once per process (under the GIL): objects are never changed, so requests share them.
    static std::map<std::string, std::shared_ptr<ObjectShape>> builtins;
    auto& slot = builtins[source];
    if (!slot) slot = std::make_shared<ObjectShape>(builtin_object(source));
    return slot;
  }
  py::gil_scoped_release release;
  return std::make_shared<ObjectShape>(load_object(source));
}

Matrix3 rotation_argument(const py::handle& value) {
  if (value.is_none()) return {1, 0, 0, 0, 1, 0, 0, 0, 1};
  const std::vector<float> v = float_values(value, "object_rotation");
  if (v.size() == 3) return rotation_from_axis_angle({v[0], v[1], v[2]});
  if (v.size() != 9) {
    throw Error("object_rotation has " + std::to_string(v.size()) + " values, expected (3, 3) or axis-angle (3,)");
  }
  Matrix3 r;
  std::copy(v.begin(), v.end(), r.begin());
  return r;
}

// A segment's schedule as `toho generate` resolves it: None (3.15 s at fps), a frame count, a τ
// spec or the τ values; `duration` (seconds) overrides the time they imply.
SegmentTiming segment_argument(const py::handle& tau, const py::handle& duration, double fps, const std::string& what) {
  SegmentTiming s;
  try {
    if (tau.is_none()) {
      const double seconds = duration.is_none() ? kDefaultSegmentSeconds : duration.cast<double>();
      s.tau = tau_from_duration(seconds, fps);
      s.duration_seconds = seconds;
    } else if (py::isinstance<py::str>(tau)) {
      const std::string spec = tau.cast<std::string>();
      s.tau = parse_tau_spec(spec);
      s.duration_seconds = static_cast<double>(std::max<size_t>(s.tau.size(), 2) - 1) / fps;
      const auto at = spec.find('@');
      if (spec.rfind("duration:", 0) == 0 && at != std::string::npos) {
        s.duration_seconds = static_cast<double>(s.tau.size() - 1) / std::stod(spec.substr(at + 1));
      }
    } else if (py::isinstance<py::int_>(tau)) {
      const auto frames = tau.cast<int64_t>();
      if (frames < 1 || frames > max_tau_frames) {
        throw Error("frames must be in [1, " + std::to_string(max_tau_frames) + "], not " + std::to_string(frames));
      }
      s.tau = tau_uniform(static_cast<uint32_t>(frames));
      s.duration_seconds = static_cast<double>(std::max<int64_t>(frames, 2) - 1) / fps;
    } else {
      s.tau = float_values(tau, what);
      validate_tau(s.tau, what);
      s.duration_seconds = static_cast<double>(std::max<size_t>(s.tau.size(), 2) - 1) / fps;
    }
    if (!duration.is_none()) s.duration_seconds = duration.cast<double>();
  } catch (const Error& e) {
    throw Error(what + ": " + e.what());
  }
  if (!(s.duration_seconds > 0) || !std::isfinite(s.duration_seconds)) {
    throw Error(what + ": the duration must be > 0 seconds");
  }
  return s;
}

py::array segment_tau(const SegmentTiming& s) {
  return own_array(std::vector<float>(s.tau), {static_cast<py::ssize_t>(s.tau.size())});
}

// The request the engine runs: the model's first task, the body on the floor where not given.
GenerateRequest resolve(const RequestSpec& spec, const GeneratorState& state) {
  GenerateRequest q;
  q.task = spec.task.empty() ? state.model->model->manifest.tasks.at(0) : spec.task;
  q.object = spec.object;
  q.object_rotation = spec.object_rotation;
  q.object_translation = spec.object_translation;
  q.betas = spec.betas;
  q.start_pose = spec.start_pose;
  if (spec.start_translation) q.start_translation = *spec.start_translation;
  q.seed = spec.seed;
  q.stream = spec.stream;
  q.approach = spec.approach;
  q.manipulation = spec.manipulation;
  q.keyframes = spec.keyframes;
  return q;
}

template <typename T>
py::array motion_view(const py::object& self, const std::vector<T> GeneratedMotion::*field,
                      std::vector<py::ssize_t> row_shape) {
  const MotionResult& r = self.cast<const MotionResult&>();
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(r.motion.frames)};
  shape.insert(shape.end(), row_shape.begin(), row_shape.end());
  py::ssize_t row = 1;
  for (const auto d : row_shape) row *= d;
  const auto& values = r.motion.*field;
  if (values.size() != static_cast<size_t>(row) * r.motion.frames) {
    shape = {static_cast<py::ssize_t>(r.motion.frames), 0};  // e.g. no contact head
  }
  return view_array(values.data(), std::move(shape), self);
}

py::dict refinement_dict(const RefinementFigures& f) {
  const auto pair = [](const auto& a) { return py::make_tuple(a[0], a[1]); };
  py::dict d;
  d["planted_intervals"] = pair(f.planted_intervals);
  d["foot_slide_cm"] = pair(f.foot_slide_cm);
  d["lowest_foot_cm"] = pair(f.lowest_foot_cm);
  d["palm_gap_cm"] = pair(f.palm_gap_cm);
  d["object_error_cm"] = pair(f.object_error_cm);
  d["object_error_degrees"] = pair(f.object_error_degrees);
  return d;
}

py::dict stats_dict(const GenerateStats& s) {
  py::dict d;
  d["chunks"] = s.chunks;
  d["seconds"] = s.seconds;
  d["stage_seconds"] = std::vector<double>(std::begin(s.stage_seconds), std::end(s.stage_seconds));
  d["output_seconds"] = s.output_seconds;
  return d;
}

py::list generate(const std::shared_ptr<GeneratorState>& state, const py::object& requests, float temperature,
                  bool refine, uint32_t max_chunk_requests, bool profile, bool raise_errors) {
  std::vector<std::shared_ptr<RequestSpec>> specs;
  if (requests.is_none()) {
    specs.push_back(py::module_::import("toho").attr("Request")().cast<std::shared_ptr<RequestSpec>>());
  } else if (py::isinstance<RequestSpec>(requests)) {
    specs.push_back(requests.cast<std::shared_ptr<RequestSpec>>());
  } else {
    for (const auto& r : requests) {
      if (!py::isinstance<RequestSpec>(r)) {
        throw Error("requests must be toho.Request objects, not " + std::string(py::str(py::type::of(r))));
      }
      specs.push_back(r.cast<std::shared_ptr<RequestSpec>>());
    }
  }
  std::vector<GenerateRequest> batch;
  batch.reserve(specs.size());
  for (const auto& s : specs) batch.push_back(resolve(*s, *state));
  GenerateOptions options;
  options.temperature = temperature;
  options.refine = refine;
  options.max_chunk_requests = max_chunk_requests;
  options.profile_stages = profile;
  std::vector<GeneratedMotion> motions = without_gil(*state->backend, [&] {
    for (size_t i = 0; i < batch.size(); ++i) {
      if (specs[i]->start_translation || batch[i].start_pose.size() != 6 * kBodyJoints) continue;
      if (!state->ground) state->ground = std::make_unique<GroundContact>(*state->body);
      try {
        batch[i].start_translation = state->ground->translation(batch[i].betas, batch[i].start_pose);
      } catch (const Error& e) {
        throw Error("request " + std::to_string(i) + ": start pose: " + e.what());
      }
    }
    GenerateStats stats;
    auto out = state->generator->generate(batch, options, &stats);
    state->last_stats = stats;
    return out;
  });
  if (raise_errors) {
    size_t failed = 0;
    std::string first;
    for (const auto& g : motions) {
      if (!g.error.empty() && failed++ == 0) first = g.error;
    }
    if (failed > 0) {
      throw Error(first + (failed > 1 ? " (and " + std::to_string(failed - 1) + " more failed requests)" : "") +
                  "; raise_errors=False returns the others, each failed Motion with its .error");
    }
  }
  py::list out;
  for (size_t i = 0; i < motions.size(); ++i) {
    auto r = std::make_unique<MotionResult>();
    r->motion = std::move(motions[i]);
    r->request = std::move(batch[i]);
    r->fps = specs[i]->fps;
    if (specs[i]->support && r->request.object) {
      r->support = support_under(*r->request.object, r->request.object_rotation, r->request.object_translation);
    }
    r->generator = state;
    out.append(py::cast(std::move(r)));
  }
  return out;
}

}  // namespace

void bind_generator(py::module_& m) {
  py::class_<MotionKeyframes>(m, "Keyframes",
                              "Stages 1 and 2's outputs for one request: give them back (Request(keyframes=...)) "
                              "to make the motion again at other tau.")
      .def(py::init([](const py::object& sampler_output, const py::object& goal_output) {
             return MotionKeyframes{float_values(sampler_output, "sampler_output"),
                                    float_values(goal_output, "goal_output")};
           }),
           py::arg("sampler_output"), py::arg("goal_output"))
      .def_property_readonly("sampler_output",
                             [](const MotionKeyframes& k) {
                               return own_array(std::vector<float>(k.sampler_output),
                                                {static_cast<py::ssize_t>(k.sampler_output.size())});
                             })
      .def_property_readonly("goal_output", [](const MotionKeyframes& k) {
        return own_array(std::vector<float>(k.goal_output), {2, static_cast<py::ssize_t>(k.goal_output.size() / 2)});
      });

  py::class_<RequestSpec, std::shared_ptr<RequestSpec>>(
      m, "Request",
      "One request. With no arguments it is `toho generate`'s default: the model's first task, the built-in mug "
      "on a table 1.6 m ahead, the body standing on the floor, 3.15 s per segment at 30 fps.")
      .def(py::init([](std::string task, const py::object& object, const py::object& object_rotation,
                       const py::object& object_translation, const py::object& betas, const py::object& start_pose,
                       const py::object& start_translation, uint64_t seed, int64_t stream, double fps,
                       const py::object& approach_tau, const py::object& approach_duration,
                       const py::object& manipulation_tau, const py::object& manipulation_duration,
                       std::optional<MotionKeyframes> keyframes, bool support) {
             if (!(fps > 0) || fps > 10000) throw Error("fps must be in (0, 10000], not " + std::to_string(fps));
             auto r = std::make_shared<RequestSpec>();
             r->task = std::move(task);
             r->object = object_argument(object);
             r->object_rotation = rotation_argument(object_rotation);
             if (!object_translation.is_none()) {
               r->object_translation = float_array<3>(object_translation, "object_translation");
             }
             if (!betas.is_none()) {
               const std::vector<float> b = float_values(betas, "betas");
               if (b.size() > kBodyShapes) {
                 throw Error("betas has " + std::to_string(b.size()) + " values, at most " +
                             std::to_string(kBodyShapes));
               }
               std::copy(b.begin(), b.end(), r->betas.begin());
             }
             r->start_pose = start_pose_argument(start_pose);
             if (!start_translation.is_none()) {
               r->start_translation = float_array<3>(start_translation, "start_translation");
             }
             r->seed = seed;
             r->stream = stream;
             r->fps = fps;
             r->approach = segment_argument(approach_tau, approach_duration, fps, "approach");
             r->manipulation = segment_argument(manipulation_tau, manipulation_duration, fps, "manipulation");
             r->keyframes = std::move(keyframes);
             r->support = support;
             return r;
           }),
           py::kw_only(), py::arg("task") = "", py::arg("object") = "mug", py::arg("object_rotation") = py::none(),
           py::arg("object_translation") = py::none(), py::arg("betas") = py::none(), py::arg("start_pose") = "stand",
           py::arg("start_translation") = py::none(), py::arg("seed") = 0, py::arg("stream") = -1,
           py::arg("fps") = 30.0, py::arg("approach_tau") = py::none(), py::arg("approach_duration") = py::none(),
           py::arg("manipulation_tau") = py::none(), py::arg("manipulation_duration") = py::none(),
           py::arg("keyframes") = py::none(), py::arg("support") = true,
           "task: one of the model's (empty: the first); object: a toho.Object, a built-in name, a mesh file or "
           "None (only with keyframes); object_rotation: (3, 3) or axis-angle (3,); betas: up to 10; start_pose: "
           "(55, 6), (55, 3, 3) or a preset ('stand', 'rest'); start_translation: None stands the body on the floor; "
           "stream: the latent stream (negative: the position in the batch); *_tau: None (3.15 s at fps), a frame "
           "count, a tau spec ('dense-start:40:1.1') or the values; *_duration: seconds; keyframes: a Motion's, to "
           "make it again at other tau; support: a box under the object in the glTF export")
      .def_readwrite("task", &RequestSpec::task)
      .def_readwrite("seed", &RequestSpec::seed)
      .def_readwrite("stream", &RequestSpec::stream)
      .def_readonly("fps", &RequestSpec::fps)
      .def_readonly("object", &RequestSpec::object)
      .def_property_readonly(
          "object_rotation",
          [](const RequestSpec& r) {
            return own_array(std::vector<float>(r.object_rotation.begin(), r.object_rotation.end()), {3, 3});
          })
      .def_readonly("object_translation", &RequestSpec::object_translation)
      .def_readonly("betas", &RequestSpec::betas)
      .def_property_readonly("start_pose",
                             [](const RequestSpec& r) {
                               return own_array(std::vector<float>(r.start_pose), {kBodyJoints, 6});
                             })
      .def_readonly("start_translation", &RequestSpec::start_translation)
      .def_property_readonly("approach_tau", [](const RequestSpec& r) { return segment_tau(r.approach); })
      .def_property_readonly("manipulation_tau", [](const RequestSpec& r) { return segment_tau(r.manipulation); })
      .def_property_readonly("approach_duration", [](const RequestSpec& r) { return r.approach.duration_seconds; })
      .def_property_readonly("manipulation_duration",
                             [](const RequestSpec& r) { return r.manipulation.duration_seconds; })
      .def_readonly("keyframes", &RequestSpec::keyframes)
      .def("__repr__", [](const RequestSpec& r) {
        return "<toho.Request " + (r.task.empty() ? std::string("(the model's first task)") : r.task) + ", " +
               (r.object ? r.object->name : std::string("no object")) + ", seed " + std::to_string(r.seed) + ", " +
               std::to_string(r.approach.tau.size()) + " + " + std::to_string(r.manipulation.tau.size()) + " frames" +
               (r.keyframes ? ", keyframes" : "") + ">";
      });

  py::class_<MotionResult>(m, "Motion",
                           "One request's motion, per frame, world frame (y up, metres). The arrays are read-only "
                           "views of the engine's own memory (no copy): .copy() one to change it.")
      .def_property_readonly("frames", [](const MotionResult& r) { return r.motion.frames; })
      .def_property_readonly("error", [](const MotionResult& r) { return r.motion.error; })
      .def_property_readonly("warnings", [](const MotionResult& r) { return r.motion.warnings; })
      .def_property_readonly("fps", [](const MotionResult& r) { return r.fps; })
      .def_property_readonly("time", [](py::object s) { return motion_view(s, &GeneratedMotion::time, {}); })
      .def_property_readonly("tau", [](py::object s) { return motion_view(s, &GeneratedMotion::tau, {}); })
      .def_property_readonly("segment", [](py::object s) { return motion_view(s, &GeneratedMotion::segment, {}); })
      .def_property_readonly("pose_6d",
                             [](py::object s) {
                               return motion_view(s, &GeneratedMotion::pose_6d, {kBodyJoints, 6});
                             })
      .def_property_readonly("rotations",
                             [](py::object s) {
                               return motion_view(s, &GeneratedMotion::rotations, {kBodyJoints, 3, 3});
                             })
      .def_property_readonly("axis_angle",
                             [](py::object s) {
                               return motion_view(s, &GeneratedMotion::axis_angle, {kBodyJoints, 3});
                             })
      .def_property_readonly("translation",
                             [](py::object s) { return motion_view(s, &GeneratedMotion::translation, {3}); })
      .def_property_readonly("joints",
                             [](py::object s) {
                               return motion_view(s, &GeneratedMotion::joints, {kBodyJoints, 3});
                             })
      .def_property_readonly("object_rotation",
                             [](py::object s) {
                               return motion_view(s, &GeneratedMotion::object_rotation, {3, 3});
                             })
      .def_property_readonly("object_translation",
                             [](py::object s) { return motion_view(s, &GeneratedMotion::object_translation, {3}); })
      .def_property_readonly("contacts", [](py::object s) { return motion_view(s, &GeneratedMotion::contacts, {8}); })
      .def_property_readonly(
          "final_object_rotation",
          [](py::object s) {
            return view_array(s.cast<const MotionResult&>().motion.final_object_rotation.data(), {3, 3}, s);
          })
      .def_property_readonly("final_object_translation",
                             [](py::object s) {
                               return view_array(s.cast<const MotionResult&>().motion.final_object_translation.data(),
                                                 {3}, s);
                             })
      .def_property_readonly("keyframes", [](const MotionResult& r) { return r.motion.keyframes; })
      .def_property_readonly("refinement",
                             [](const MotionResult& r) -> py::object {
                               if (!r.motion.refinement) return py::none();
                               return refinement_dict(*r.motion.refinement);
                             })
      .def_property_readonly("task", [](const MotionResult& r) { return r.request.task; })
      .def_property_readonly("start_translation", [](const MotionResult& r) { return r.request.start_translation; })
      .def("__repr__", [](const MotionResult& r) {
        return r.motion.error.empty()
                   ? "<toho.Motion " + r.request.task + ", " + std::to_string(r.motion.frames) + " frames>"
                   : "<toho.Motion failed: " + r.motion.error + ">";
      });

  py::class_<GeneratorState, std::shared_ptr<GeneratorState>>(
      m, "Generator", "The whole TOHO request on one backend (toho/generator.hpp).")
      .def(py::init([](const py::object& model, const py::object& body, const py::object& backend,
                       const py::object& context, const std::string& device) {
             auto state = std::make_shared<GeneratorState>();
             state->model = model_argument(model);
             state->body = body_argument(body);
             state->backend = backend_argument(backend, context, device);
             without_gil(*state->backend, [&] {
               state->generator =
                   std::make_unique<Generator>(*state->backend->backend, *state->model->model, *state->body);
             });
             return state;
           }),
           py::kw_only(), py::arg("model") = py::none(), py::arg("body") = py::none(), py::arg("backend") = "auto",
           py::arg("context") = py::none(), py::arg("device") = "",
           "model: a toho.Model or a toho-weights file (None: the embedded default model); body: a toho.Body or a "
           "SMPL-X .npz (None: the procedural body); backend: 'auto', 'cpu', 'vulkan' or a toho.Backend; context: "
           "a toho.Context for vulkan; device: the Vulkan device otherwise")
      .def("generate", &generate, py::arg("requests") = py::none(), py::kw_only(), py::arg("temperature") = 1.0f,
           py::arg("refine") = true, py::arg("max_chunk_requests") = 0, py::arg("profile") = false,
           py::arg("raise_errors") = true,
           "requests: a list of toho.Request (or one; None: the default request) -> a list of toho.Motion. A bad "
           "request raises toho.Error naming it (raise_errors=False: the others run and it comes back with .error). "
           "refine: stage 5 (docs/REFINEMENT.md); profile: time each stage (stats).")
      .def(
          "chunk_capacity",
          [](const GeneratorState& s, uint64_t frames) { return s.generator->chunk_capacity(frames); },
          py::arg("frames_per_request"))
      .def_property_readonly("model", [](const GeneratorState& s) { return s.model; })
      .def_property_readonly("body", [](const GeneratorState& s) { return s.body; })
      .def_property_readonly("backend", [](const GeneratorState& s) { return s.backend; })
      .def_property_readonly(
          "stats", [](const GeneratorState& s) { return stats_dict(s.last_stats); },
          "The last generate()'s chunks and seconds (stage_seconds with profile=True).")
      .def("__repr__", [](const GeneratorState& s) {
        return "<toho.Generator " + s.model->name + " on " + s.backend->backend->name() + ">";
      });
}

}  // namespace toho::python
