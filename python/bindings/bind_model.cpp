#include <pybind11/stl.h>

#include "python/bindings/arrays.hpp"
#include "python/bindings/bindings.hpp"
#include "python/bindings/handles.hpp"
#include "toho/default_model.hpp"
#include "toho/error.hpp"

namespace toho::python {

MotionModelInfo ModelHandle::info() const {
  return {name, embedded, model->manifest.provenance, model_fingerprint(*model)};
}

std::shared_ptr<ModelHandle> model_argument(const py::handle& model) {
  if (model.is_none()) {
    static std::shared_ptr<ModelHandle> embedded;  // under the GIL
    if (!embedded) {
      auto loaded = [] {
        py::gil_scoped_release release;
        return std::make_shared<const Model>(load_default_model());
      }();
      embedded = std::make_shared<ModelHandle>(ModelHandle{std::move(loaded), std::string(default_model_name()), true});
    }
    return embedded;
  }
  if (py::isinstance<ModelHandle>(model)) return model.cast<std::shared_ptr<ModelHandle>>();
  const std::string path = path_text(model);
  py::gil_scoped_release release;
  return std::make_shared<ModelHandle>(ModelHandle{std::make_shared<const Model>(load_model(path)), path, false});
}

namespace {

StorageType storage_type(const std::string& name) {
  if (name == "f32") return StorageType::f32;
  if (name == "f16") return StorageType::f16;
  if (name == "bf16") return StorageType::bf16;
  throw Error("storage must be 'f32', 'f16' or 'bf16', not '" + name + "'");
}

const HostTensor& tensor_of(const ModelHandle& h, const std::string& name) {
  const auto found = h.model->tensors.find(name);
  if (found == h.model->tensors.end()) throw Error("the model has no tensor '" + name + "' (see Model.tensor_names)");
  return found->second;
}

}  // namespace

void bind_model(py::module_& m) {
  py::class_<ModelHandle, std::shared_ptr<ModelHandle>>(m, "Model",
                                                        "A TOHO model: manifest and fp32 weights (toho/model.hpp).")
      .def_property_readonly("name", [](const ModelHandle& h) { return h.name; })
      .def_property_readonly("embedded", [](const ModelHandle& h) { return h.embedded; })
      .def_property_readonly("provenance", [](const ModelHandle& h) { return h.model->manifest.provenance; })
      .def_property_readonly("tasks", [](const ModelHandle& h) { return h.model->manifest.tasks; })
      .def_property_readonly("goal_tasks", [](const ModelHandle& h) { return h.model->manifest.goal_tasks; })
      .def_property_readonly("joints", [](const ModelHandle& h) { return h.model->manifest.joints; })
      .def_property_readonly("contact_head", [](const ModelHandle& h) { return h.model->manifest.contact_head; })
      .def_property_readonly("fingerprint", [](const ModelHandle& h) { return model_fingerprint(*h.model); })
      .def_property_readonly(
          "manifest",
          [](const ModelHandle& h) { return py::module_::import("json").attr("loads")(h.model->manifest.to_json()); },
          "Every hyperparameter (docs/WEIGHTS.md), as the file's JSON manifest.")
      .def_property_readonly("tensor_names",
                             [](const ModelHandle& h) {
                               std::vector<std::string> names;
                               for (const auto& [name, t] : h.model->tensors) names.push_back(name);
                               return names;
                             })
      .def(
          "tensor",
          [](py::object self, const std::string& name) {
            const HostTensor& t = tensor_of(self.cast<const ModelHandle&>(), name);
            return view_array(t.values.data(), std::vector<py::ssize_t>(t.shape.begin(), t.shape.end()), self);
          },
          py::arg("name"), "A tensor's fp32 values (read-only, no copy).")
      .def(
          "save",
          [](const ModelHandle& h, const py::object& path, const std::string& storage) {
            const std::string file = path_text(path);
            const StorageType type = storage_type(storage);
            py::gil_scoped_release release;
            save_model(*h.model, file, type);
          },
          py::arg("path"), py::arg("storage") = "f32", "Writes a toho-weights file (f32, f16 or bf16), atomically.")
      .def("__repr__",
           [](const ModelHandle& h) { return "<toho.Model " + h.name + " (" + h.model->manifest.provenance + ")>"; });

  m.def(
      "load_model", [](const py::object& path) { return model_argument(path); }, py::arg("path"),
      "Reads and checks a toho-weights file (docs/WEIGHTS.md).");
  m.def(
      "default_model", [] { return model_argument(py::none()); },
      "The model compiled into the library (what `toho generate` runs without --model).");
  m.def(
      "init_model",
      [](const std::string& preset, uint64_t seed) {
        const ModelManifest manifest = manifest_preset(preset);
        py::gil_scoped_release release;
        return std::make_shared<ModelHandle>(
            ModelHandle{std::make_shared<const Model>(init_model(manifest, seed)), "init:" + preset, false});
      },
      py::arg("preset") = "demo", py::arg("seed") = 0,
      "Untrained seeded weights of a preset ('demo' or 'paper'), the same bits on every machine.");
}

}  // namespace toho::python
