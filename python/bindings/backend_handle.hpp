#pragma once
// A backend as the module holds it: shared by the Generators, Inbetweeners and results made on
// it, with the Context it runs on and one lock. Engine calls run with the GIL released, so two
// Python threads could reach one device at once; a Context is used by one thread at a time
// (toho/context.hpp), hence a lock per Context, taken for every call.
#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <string>
#include <utility>

#include "toho/backend.hpp"
#include "toho/context.hpp"

namespace toho::python {

namespace py = pybind11;

struct ContextHandle {
  std::shared_ptr<Context> context;
  std::shared_ptr<std::mutex> lock = std::make_shared<std::mutex>();
};

struct BackendHandle {
  std::shared_ptr<ContextHandle> context;  // none for the cpu backend; the backend refers to it
  std::shared_ptr<std::mutex> lock;        // the context's, or the cpu backend's own
  std::unique_ptr<Backend> backend;
  std::string note;                      // how it was chosen, as `toho generate` prints it
  ~BackendHandle() { backend.reset(); }  // before the context it runs on
};

// kind: "cpu", "vulkan" or "auto" (a GPU if there is one, else cpu, as `toho generate`). A given
// context is used by "vulkan" and "auto"; else one is made for `device` (index or name).
std::shared_ptr<BackendHandle> make_backend(const std::string& kind, std::shared_ptr<ContextHandle> context,
                                            const std::string& device, int threads);
// A `backend=` argument: a toho.Backend, or a kind string for make_backend.
std::shared_ptr<BackendHandle> backend_argument(const py::handle& backend, const py::handle& context,
                                                const std::string& device);

// Runs `work` without the GIL, holding the backend's lock.
template <typename Work>
auto without_gil(BackendHandle& backend, Work&& work) {
  py::gil_scoped_release release;
  const std::lock_guard<std::mutex> hold(*backend.lock);
  return std::forward<Work>(work)();
}

}  // namespace toho::python
