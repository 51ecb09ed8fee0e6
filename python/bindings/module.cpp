// `import toho`: the engine from Python (docs/PYTHON.md). Every toho::Error the engine throws
// arrives as toho.Error with the engine's message; engine calls run with the GIL released.
#include <pybind11/pybind11.h>

#include "python/bindings/bindings.hpp"
#include "toho/error.hpp"
#include "toho/toho.hpp"

PYBIND11_MODULE(toho, m) {
  namespace py = pybind11;
  m.doc() = "toho-vk: TOHO human-object interaction motion generation on Vulkan or the CPU (docs/PYTHON.md)";
  m.attr("__version__") = toho::version();
  py::register_exception<toho::Error>(m, "Error", PyExc_RuntimeError);
  toho::python::bind_context(m);
  toho::python::bind_model(m);
  toho::python::bind_body(m);
  toho::python::bind_object(m);
  toho::python::bind_rotation(m);
  toho::python::bind_tau(m);
  toho::python::bind_inbetween(m);
  toho::python::bind_generator(m);
  toho::python::bind_export(m);
}
