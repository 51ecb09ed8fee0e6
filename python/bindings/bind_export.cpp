#include "python/bindings/arrays.hpp"
#include "python/bindings/bindings.hpp"
#include "python/bindings/generator_types.hpp"
#include "toho/error.hpp"
#include "toho/motion_export.hpp"

namespace toho::python {

namespace {

// The export of a Motion with what made it: its Generator's body and model, its request.
template <typename Write>
void export_motion(const MotionResult& r, const py::object& path, const std::string& name, Write write) {
  if (!r.motion.error.empty()) throw Error("the motion failed (" + r.motion.error + "): nothing to export");
  const std::string file = path_text(path);
  const MotionModelInfo info = r.generator->model->info();
  const MotionExportInput input{&r.motion, r.generator->body.get(), r.request.betas, r.request.object.get(), name, info,
                                r.support, {&r.request, {}}};
  py::gil_scoped_release release;
  write(file, input);
}

double frame_rate_of(const MotionResult& r, const py::object& frame_rate) {
  return frame_rate.is_none() ? r.fps : frame_rate.cast<double>();
}

}  // namespace

void bind_export(py::module_& m) {
  m.def(
      "write_glb",
      [](const py::object& path, const MotionResult& motion, const std::string& name) {
        export_motion(motion, path, name,
                      [](const std::string& file, const MotionExportInput& input) { write_glb(file, input); });
      },
      py::arg("path"), py::arg("motion"), py::arg("name") = "motion",
      "glTF 2.0 binary: the shaped, skinned body, its skeleton, the object, its support box and the animation "
      "(docs/EXPORTS.md).");
  m.def(
      "write_amass_npz",
      [](const py::object& path, const MotionResult& motion, const py::object& frame_rate) {
        const double fps = frame_rate_of(motion, frame_rate);
        export_motion(motion, path, "motion", [fps](const std::string& file, const MotionExportInput& input) {
          write_amass_npz(file, input, fps);
        });
      },
      py::arg("path"), py::arg("motion"), py::arg("frame_rate") = py::none(),
      "AMASS-style .npz (poses, trans, betas, the object's motion, frame times; the source_* keys `toho upsample` "
      "reads). frame_rate: None is the request's fps.");
  m.def(
      "write_motion_json",
      [](const py::object& path, const MotionResult& motion, const py::object& frame_rate) {
        const double fps = frame_rate_of(motion, frame_rate);
        export_motion(motion, path, "motion", [fps](const std::string& file, const MotionExportInput& input) {
          write_motion_json(file, input, fps);
        });
      },
      py::arg("path"), py::arg("motion"), py::arg("frame_rate") = py::none(), "Every per-frame output as JSON arrays.");
}

}  // namespace toho::python
