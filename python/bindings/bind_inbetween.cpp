#include <pybind11/stl.h>

#include "python/bindings/arrays.hpp"
#include "python/bindings/backend_handle.hpp"
#include "python/bindings/bindings.hpp"
#include "python/bindings/handles.hpp"
#include "toho/error.hpp"
#include "toho/inbetween.hpp"

namespace toho::python {

namespace {

struct InbetweenerState {
  std::shared_ptr<BackendHandle> backend;
  std::shared_ptr<ModelHandle> model;
  std::unique_ptr<Inbetweener> inbetweener;
  ~InbetweenerState() { inbetweener.reset(); }  // before the backend it runs on
};

// A synthesized motion keeps its Inbetweener (and so the backend its weights live on).
struct InbetweenMotion {
  std::shared_ptr<InbetweenerState> owner;
  std::unique_ptr<Motion> motion;
};

struct Frames {
  MotionFrames frames;
  uint32_t joints = 0;
  size_t contacts = 0;  // per frame
};

std::vector<SegmentKeyframes> keyframes_argument(const py::handle& value) {
  std::vector<SegmentKeyframes> out;
  if (py::isinstance<SegmentKeyframes>(value)) {
    out.push_back(value.cast<SegmentKeyframes>());
    return out;
  }
  for (const auto& k : value) {
    if (!py::isinstance<SegmentKeyframes>(k)) {
      throw Error("keyframes must be toho.SegmentKeyframes, not " + std::string(py::str(py::type::of(k))));
    }
    out.push_back(k.cast<SegmentKeyframes>());
  }
  return out;
}

// taus: one vector for every sequence (1-D), or one per sequence.
bool one_vector(const py::handle& taus) {
  if (py::isinstance<py::array>(taus)) return taus.attr("ndim").cast<int>() == 1;
  if (!py::isinstance<py::sequence>(taus) || py::len(taus) == 0) return true;
  const py::object first = taus[py::int_(0)];
  return !py::isinstance<py::sequence>(first) && !py::isinstance<py::array>(first);
}

std::vector<std::vector<float>> taus_argument(const py::handle& value, size_t sequences) {
  if (one_vector(value)) return std::vector<std::vector<float>>(sequences, float_values(value, "taus"));
  std::vector<std::vector<float>> taus;
  for (const auto& t : value) taus.push_back(float_values(t, "taus[" + std::to_string(taus.size()) + "]"));
  if (taus.size() != sequences) {
    throw Error("taus has " + std::to_string(taus.size()) + " vectors for " + std::to_string(sequences) +
                " sequences (give one per sequence, or one for all)");
  }
  return taus;
}

py::array frames_view(const py::object& self, const std::vector<float> MotionFrames::*field, uint64_t first,
                      uint64_t rows, std::vector<py::ssize_t> row_shape) {
  const Frames& f = self.cast<const Frames&>();
  py::ssize_t row = 1;
  for (const auto d : row_shape) row *= d;
  std::vector<py::ssize_t> shape = {static_cast<py::ssize_t>(rows)};
  shape.insert(shape.end(), row_shape.begin(), row_shape.end());
  return view_array((f.frames.*field).data() + first * static_cast<uint64_t>(row), std::move(shape), self);
}

py::dict sequence_dict(const py::object& self, size_t s) {
  const Frames& f = self.cast<const Frames&>();
  const size_t sequences = f.frames.offsets.empty() ? 0 : f.frames.offsets.size() - 1;
  if (s >= sequences) throw py::index_error("sequence " + std::to_string(s) + " of " + std::to_string(sequences));
  const uint64_t first = f.frames.offsets[s], rows = f.frames.offsets[s + 1] - first;
  const auto c = static_cast<py::ssize_t>(f.contacts);
  py::dict d;
  d["rotations"] = frames_view(self, &MotionFrames::rotations, first, rows, {f.joints, 3, 3});
  d["translations"] = frames_view(self, &MotionFrames::translations, first, rows, {3});
  d["contacts"] = frames_view(self, &MotionFrames::contacts, first, rows, {c});
  return d;
}

}  // namespace

void bind_inbetween(py::module_& m) {
  py::class_<SegmentKeyframes>(m, "SegmentKeyframes",
                               "Two keyframes of one segment, segment frame: poses as 6D rows (joints, 6) and SMPL-X "
                               "translations.")
      .def(py::init([](const py::object& start_pose, const py::object& end_pose, const py::object& start_translation,
                       const py::object& end_translation) {
             SegmentKeyframes k;
             k.start_pose = float_values(start_pose, "start_pose");
             k.end_pose = float_values(end_pose, "end_pose");
             if (!start_translation.is_none())
               k.start_translation = float_array<3>(start_translation, "start_translation");
             if (!end_translation.is_none()) k.end_translation = float_array<3>(end_translation, "end_translation");
             return k;
           }),
           py::arg("start_pose"), py::arg("end_pose"), py::arg("start_translation") = py::none(),
           py::arg("end_translation") = py::none())
      .def_property_readonly(
          "start_pose",
          [](const SegmentKeyframes& k) {
            return own_array(std::vector<float>(k.start_pose), {static_cast<py::ssize_t>(k.start_pose.size() / 6), 6});
          })
      .def_property_readonly(
          "end_pose",
          [](const SegmentKeyframes& k) {
            return own_array(std::vector<float>(k.end_pose), {static_cast<py::ssize_t>(k.end_pose.size() / 6), 6});
          })
      .def_readonly("start_translation", &SegmentKeyframes::start_translation)
      .def_readonly("end_translation", &SegmentKeyframes::end_translation);

  py::class_<Frames>(m, "Frames",
                     "Evaluated frames of every sequence (no copy): rotations (N, joints, 3, 3), translations (N, 3), "
                     "contacts (N, C) logits; frames[s] is sequence s's part, offsets bound them.")
      .def_property_readonly("offsets",
                             [](py::object self) {
                               const auto& o = self.cast<const Frames&>().frames.offsets;
                               return view_array(o.data(), {static_cast<py::ssize_t>(o.size())}, self);
                             })
      .def_property_readonly(
          "rotations",
          [](py::object self) {
            const Frames& f = self.cast<const Frames&>();
            return frames_view(self, &MotionFrames::rotations, 0, f.frames.frames(), {f.joints, 3, 3});
          })
      .def_property_readonly("translations",
                             [](py::object self) {
                               return frames_view(self, &MotionFrames::translations, 0,
                                                  self.cast<const Frames&>().frames.frames(), {3});
                             })
      .def_property_readonly("contacts",
                             [](py::object self) {
                               const Frames& f = self.cast<const Frames&>();
                               return frames_view(self, &MotionFrames::contacts, 0, f.frames.frames(),
                                                  {static_cast<py::ssize_t>(f.contacts)});
                             })
      .def("__len__",
           [](const Frames& f) { return f.frames.offsets.empty() ? size_t{0} : f.frames.offsets.size() - 1; })
      .def("__getitem__", &sequence_dict);

  py::class_<InbetweenMotion>(m, "InbetweenMotion", "Synthesized INR weights of every sequence, kept on the backend.")
      .def_property_readonly("sequences", [](const InbetweenMotion& im) { return im.motion->sequences(); })
      .def(
          "evaluate",
          [](const InbetweenMotion& im, const py::object& taus, uint32_t chunk_frames) {
            const auto tau = taus_argument(taus, im.motion->sequences());
            auto f = std::make_unique<Frames>();
            f->joints = im.owner->model->model->manifest.joints;
            f->frames = without_gil(*im.owner->backend, [&] {
              if (chunk_frames == 0) return im.motion->evaluate(tau);
              // In chunks: device memory bounded, host arrays filled as each chunk is done.
              MotionFrames out;
              out.offsets.push_back(0);
              for (const auto& t : tau) out.offsets.push_back(out.offsets.back() + t.size());
              im.motion->evaluate(tau, chunk_frames, [&](uint64_t, uint64_t, auto r, auto t, auto c) {
                out.rotations.insert(out.rotations.end(), r.begin(), r.end());
                out.translations.insert(out.translations.end(), t.begin(), t.end());
                out.contacts.insert(out.contacts.end(), c.begin(), c.end());
              });
              return out;
            });
            const uint64_t n = f->frames.frames();
            f->contacts = n == 0 ? 0 : f->frames.contacts.size() / n;
            return f;
          },
          py::arg("taus"), py::arg("chunk_frames") = 0,
          "taus: one tau vector per sequence, or one for all (values in [0, 1], any order) -> toho.Frames. "
          "chunk_frames > 0 bounds the device memory to that many frames at a time.");

  py::class_<InbetweenerState, std::shared_ptr<InbetweenerState>>(
      m, "Inbetweener", "Stage 3 alone (toho/inbetween.hpp): keyframes -> INR weights -> frames at any tau.")
      .def(py::init([](const py::object& model, const py::object& backend, const py::object& context,
                       const std::string& device) {
             auto state = std::make_shared<InbetweenerState>();
             state->model = model_argument(model);
             state->backend = backend_argument(backend, context, device);
             without_gil(*state->backend, [&] {
               state->inbetweener = std::make_unique<Inbetweener>(*state->backend->backend, *state->model->model);
             });
             return state;
           }),
           py::kw_only(), py::arg("model") = py::none(), py::arg("backend") = "auto", py::arg("context") = py::none(),
           py::arg("device") = "")
      .def(
          "synthesize",
          [](const std::shared_ptr<InbetweenerState>& state, const py::object& keyframes) {
            const auto segments = keyframes_argument(keyframes);
            auto im = std::make_unique<InbetweenMotion>();
            im->owner = state;
            im->motion = without_gil(
                *state->backend, [&] { return std::make_unique<Motion>(state->inbetweener->synthesize(segments)); });
            return im;
          },
          py::arg("keyframes"),
          "keyframes: a toho.SegmentKeyframes or a list of them -> toho.InbetweenMotion (one hypernetwork pass and "
          "FMM synthesis per segment).")
      .def_property_readonly("model", [](const InbetweenerState& s) { return s.model; })
      .def_property_readonly("backend", [](const InbetweenerState& s) { return s.backend; });
}

}  // namespace toho::python
