#include "python/bindings/backend_handle.hpp"

#include "toho/error.hpp"

namespace toho::python {

std::shared_ptr<BackendHandle> make_backend(const std::string& kind, std::shared_ptr<ContextHandle> context,
                                            const std::string& device, int threads) {
  if (kind != "cpu" && kind != "vulkan" && kind != "auto") {
    throw Error("backend must be 'vulkan', 'cpu' or 'auto', not '" + kind + "'");
  }
  if (threads < 0) throw Error("threads must be >= 0 (0: every hardware thread), not " + std::to_string(threads));
  auto handle = std::make_shared<BackendHandle>();
  py::gil_scoped_release release;  // making a Vulkan device takes a while
  if (kind != "cpu") {
    if (!context) {
      ContextOptions options;
      options.device_selector = device;
      try {
        context = std::make_shared<ContextHandle>(ContextHandle{Context::create(options)});
      } catch (const Error& e) {
        if (kind == "vulkan") throw;
        handle->note = std::string("no Vulkan device (") + e.what() + "): using the cpu backend";
      }
    }
    // auto takes a GPU only: on a CPU Vulkan device (lavapipe) Eigen is faster.
    if (context && (kind == "vulkan" || context->context->caps().is_gpu())) {
      handle->backend = make_vulkan_backend(*context->context);
      handle->context = std::move(context);
      handle->lock = handle->context->lock;
      handle->note = "backend: vulkan on " + handle->context->context->caps().name;
    } else if (context) {
      handle->note =
          "backend: cpu (no GPU; the Vulkan device is " + context->context->caps().name + ", slower than Eigen here)";
    }
  }
  if (!handle->backend) {
    CpuBackendOptions options;
    options.threads = threads;
    handle->backend = make_cpu_backend(options);
    handle->lock = std::make_shared<std::mutex>();
    if (handle->note.empty()) handle->note = "backend: cpu";
  }
  return handle;
}

std::shared_ptr<BackendHandle> backend_argument(const py::handle& backend, const py::handle& context,
                                                const std::string& device) {
  if (py::isinstance<BackendHandle>(backend)) {
    if (!context.is_none()) throw Error("give context= to toho.Backend, not beside a toho.Backend");
    return backend.cast<std::shared_ptr<BackendHandle>>();
  }
  if (!py::isinstance<py::str>(backend)) {
    throw Error("backend must be 'vulkan', 'cpu', 'auto' or a toho.Backend, not " +
                std::string(py::str(py::type::of(backend))));
  }
  std::shared_ptr<ContextHandle> chosen;
  if (!context.is_none()) {
    if (!py::isinstance<ContextHandle>(context)) {
      throw Error("context must be a toho.Context, not " + std::string(py::str(py::type::of(context))));
    }
    chosen = context.cast<std::shared_ptr<ContextHandle>>();
  }
  return make_backend(backend.cast<std::string>(), std::move(chosen), device, 0);
}

}  // namespace toho::python
