#include <pybind11/stl.h>

#include "python/bindings/arrays.hpp"
#include "python/bindings/bindings.hpp"
#include "toho/error.hpp"
#include "toho/object.hpp"

namespace toho::python {

namespace {

ObjectLoadOptions load_options(uint32_t samples, uint64_t seed, float scale) {
  ObjectLoadOptions options;
  options.sample_count = samples;
  options.seed = seed;
  options.scale = scale;
  return options;
}

template <typename T>
py::array object_view(const py::object& self, const std::vector<T> ObjectShape::*field) {
  const auto& values = self.cast<const ObjectShape&>().*field;
  return view_array(values.data(), {static_cast<py::ssize_t>(values.size()) / 3, 3}, self);
}

}  // namespace

void bind_object(py::module_& m) {
  py::class_<ObjectShape, std::shared_ptr<ObjectShape>>(
      m, "Object", "A request's object: a mesh or a point cloud, object-local, metres (toho/object.hpp).")
      .def_readonly("name", &ObjectShape::name)
      .def_readonly("radius", &ObjectShape::radius)
      .def_readonly("warnings", &ObjectShape::warnings)
      .def_property_readonly("is_point_cloud", &ObjectShape::is_point_cloud)
      .def_property_readonly("points", [](py::object self) { return object_view(self, &ObjectShape::points); })
      .def_property_readonly("vertices", [](py::object self) { return object_view(self, &ObjectShape::vertices); })
      .def_property_readonly("triangles", [](py::object self) { return object_view(self, &ObjectShape::triangles); })
      .def("__repr__", [](const ObjectShape& o) {
        return "<toho.Object " + o.name + " (" + std::to_string(o.point_count()) + " points)>";
      });

  m.def("builtin_object_names", &builtin_object_names);
  m.def(
      "builtin_object",
      [](const std::string& name, uint32_t samples, uint64_t seed, float scale) {
        return std::make_shared<ObjectShape>(builtin_object(name, load_options(samples, seed, scale)));
      },
      py::arg("name"), py::arg("samples") = 2048, py::arg("seed") = 0, py::arg("scale") = 1.0f,
      "mug, bottle, box, bowl, ball or crate (docs/OBJECTS.md), its surface sampled at `samples` points.");
  m.def(
      "load_object",
      [](const py::object& path, uint32_t samples, uint64_t seed, float scale) {
        const std::string file = path_text(path);
        py::gil_scoped_release release;
        return std::make_shared<ObjectShape>(load_object(file, load_options(samples, seed, scale)));
      },
      py::arg("path"), py::arg("samples") = 2048, py::arg("seed") = 0, py::arg("scale") = 1.0f,
      "An .obj or .ply mesh or point cloud.");
  m.def(
      "object_from_points",
      [](std::string name, const py::object& points) {
        return std::make_shared<ObjectShape>(object_from_points(std::move(name), float_values(points, "points")));
      },
      py::arg("name"), py::arg("points"), "A point cloud: (N, 3) object-local points.");
  m.def(
      "object_from_mesh",
      [](std::string name, const py::object& vertices, const py::object& triangles, uint32_t samples, uint64_t seed,
         float scale) {
        const auto t = py::array_t<uint32_t, py::array::c_style | py::array::forcecast>::ensure(triangles);
        if (!t) throw Error("triangles: expected an (T, 3) array of vertex indices");
        return std::make_shared<ObjectShape>(object_from_mesh(std::move(name), float_values(vertices, "vertices"),
                                                              std::vector<uint32_t>(t.data(), t.data() + t.size()),
                                                              load_options(samples, seed, scale)));
      },
      py::arg("name"), py::arg("vertices"), py::arg("triangles"), py::arg("samples") = 2048, py::arg("seed") = 0,
      py::arg("scale") = 1.0f, "A triangle mesh: (V, 3) vertices, (T, 3) indices.");
}

}  // namespace toho::python
