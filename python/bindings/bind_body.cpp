#include <pybind11/stl.h>

#include "python/bindings/arrays.hpp"
#include "python/bindings/bindings.hpp"
#include "python/bindings/handles.hpp"
#include "toho/body_pose.hpp"

namespace toho::python {

std::shared_ptr<BodyModel> body_argument(const py::handle& body) {
  if (body.is_none()) {
    // The library's own instance, never freed and never changed (Body has no setters).
    static const std::shared_ptr<BodyModel> procedural(std::shared_ptr<BodyModel>(),
                                                       const_cast<BodyModel*>(&procedural_body()));
    return procedural;
  }
  if (py::isinstance<BodyModel>(body)) return body.cast<std::shared_ptr<BodyModel>>();
  const std::string path = path_text(body);
  py::gil_scoped_release release;
  return std::make_shared<BodyModel>(load_smplx(path));
}

namespace {

template <typename T>
py::array body_view(const py::object& self, const std::vector<T> BodyModel::*field, py::ssize_t columns) {
  const auto& values = self.cast<const BodyModel&>().*field;
  return view_array(values.data(), {static_cast<py::ssize_t>(values.size()) / columns, columns}, self);
}

}  // namespace

void bind_body(py::module_& m) {
  py::class_<BodyModel, std::shared_ptr<BodyModel>>(m, "Body",
                                                    "A body model in the SMPL-X form (toho/body.hpp); read-only.")
      .def_readonly("name", &BodyModel::name)
      .def_readonly("gender", &BodyModel::gender)
      .def_readonly("vertex_count", &BodyModel::vertex_count)
      .def_property_readonly("v_template", [](py::object self) { return body_view(self, &BodyModel::v_template, 3); })
      .def_property_readonly("faces", [](py::object self) { return body_view(self, &BodyModel::faces, 3); })
      .def_property_readonly("skin_weights",
                             [](py::object self) { return body_view(self, &BodyModel::skin_weights, kBodyJoints); })
      .def_property_readonly("joint_template",
                             [](py::object self) { return body_view(self, &BodyModel::joint_template, 3); })
      .def_property_readonly("parents",
                             [](py::object self) {
                               const auto& b = self.cast<const BodyModel&>();
                               return view_array(b.parents.data(), {static_cast<py::ssize_t>(b.parents.size())}, self);
                             })
      .def_property_readonly("marker_vertices", [](const BodyModel& b) { return b.markers.vertices(); })
      .def_property_readonly("marker_names", [](const BodyModel& b) { return b.markers.names(); })
      .def("__repr__", [](const BodyModel& b) {
        return "<toho.Body " + b.name + " (" + b.gender + ", " + std::to_string(b.vertex_count) + " vertices)>";
      });

  m.attr("joint_names") = std::vector<std::string>(kSmplxJointNames.begin(), kSmplxJointNames.end());
  m.attr("joint_parents") = std::vector<int32_t>(kSmplxParents.begin(), kSmplxParents.end());
  m.def(
      "procedural_body", [] { return body_argument(py::none()); },
      "The procedural default body that ships inside the library.");
  m.def(
      "load_smplx",
      [](const py::object& path, const py::object& marker_file) {
        const std::string npz = path_text(path);
        SmplxLoadOptions options;
        if (!marker_file.is_none()) options.marker_file = path_text(marker_file);
        py::gil_scoped_release release;
        return std::make_shared<BodyModel>(load_smplx(npz, options));
      },
      py::arg("path"), py::arg("marker_file") = py::none(),
      "Reads SMPLX_NEUTRAL/MALE/FEMALE.npz as released; marker_file: a JSON marker table (docs/BODY.md).");
  m.def(
      "preset_pose",
      [](const std::string& name) {
        return own_array(preset_pose(name), {kBodyJoints, 3, 3});
      },
      py::arg("name"), "A named pose ('rest', 'stand', 'demo'): (55, 3, 3) local rotations.");
}

}  // namespace toho::python
