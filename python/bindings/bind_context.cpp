#include <pybind11/stl.h>

#include "python/bindings/backend_handle.hpp"
#include "python/bindings/bindings.hpp"
#include "toho/error.hpp"

namespace toho::python {

namespace {

py::dict caps_dict(const DeviceCaps& c) {
  py::dict d;
  d["name"] = c.name;
  d["type"] = to_string(c.type);
  d["vendor_id"] = c.vendor_id;
  d["device_id"] = c.device_id;
  d["api_version"] = c.api_version_string();
  d["driver_name"] = c.driver_name;
  d["driver_info"] = c.driver_info;
  d["subgroup_size"] = c.subgroup_size;
  d["max_shared_memory_bytes"] = c.max_shared_memory_bytes;
  d["max_storage_buffer_range"] = c.max_storage_buffer_range;
  d["fp16_arithmetic"] = c.fp16_arithmetic;
  d["unified_memory"] = c.unified_memory;
  return d;
}

}  // namespace

void bind_context(py::module_& m) {
  py::class_<ContextHandle, std::shared_ptr<ContextHandle>>(m, "Context",
                                                            "A Vulkan device to run the engine on (toho/context.hpp).")
      .def(py::init([](const std::string& device, bool validation) {
             ContextOptions options;
             options.device_selector = device;
             options.validation = validation;
             py::gil_scoped_release release;
             return std::make_shared<ContextHandle>(ContextHandle{Context::create(options)});
           }),
           py::arg("device") = "", py::arg("validation") = false,
           "device: index or name substring (empty: $TOHO_DEVICE, else the best device); validation: the "
           "Khronos validation layer (also TOHO_VALIDATION=1)")
      .def_property_readonly("caps", [](const ContextHandle& c) { return caps_dict(c.context->caps()); })
      .def_property_readonly("device_name", [](const ContextHandle& c) { return c.context->caps().name; })
      .def_property_readonly("submit_count", [](const ContextHandle& c) { return c.context->submit_count(); })
      .def("__repr__", [](const ContextHandle& c) { return "<toho.Context on " + c.context->caps().name + ">"; });

  py::class_<BackendHandle, std::shared_ptr<BackendHandle>>(
      m, "Backend", "Where the networks run: 'cpu' (Eigen) or 'vulkan'; shareable by Generators and Inbetweeners.")
      .def(py::init([](const std::string& kind, std::shared_ptr<ContextHandle> context, const std::string& device,
                       int threads) { return make_backend(kind, std::move(context), device, threads); }),
           py::arg("kind") = "auto", py::arg("context") = nullptr, py::arg("device") = "", py::arg("threads") = 0,
           "kind: 'vulkan', 'cpu' or 'auto' (a GPU if there is one, else cpu); context: a toho.Context for vulkan; "
           "device: the Vulkan device when no context is given; threads: the cpu backend's (0: all)")
      .def_property_readonly("name", [](const BackendHandle& b) { return b.backend->name(); })
      .def_property_readonly(
          "kind",
          [](const BackendHandle& b) { return std::string(b.backend->kind() == BackendKind::cpu ? "cpu" : "vulkan"); })
      .def_property_readonly("note", [](const BackendHandle& b) { return b.note; })
      .def_property_readonly("context", [](const BackendHandle& b) { return b.context; })
      .def("__repr__", [](const BackendHandle& b) { return "<toho.Backend " + b.backend->name() + ">"; });

  m.def(
      "list_devices",
      [] {
        const auto devices = [] {
          py::gil_scoped_release release;
          return list_devices();
        }();
        py::list out;
        for (const auto& d : devices) out.append(caps_dict(d));
        return out;
      },
      "Every Vulkan device of this machine, as dicts (name, type, driver, ...).");
}

}  // namespace toho::python
