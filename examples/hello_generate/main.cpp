// The smallest program on toho: one request on the embedded default model and the procedural
// body, on the cpu backend (or `--vulkan` for the first Vulkan device), printing where the
// pelvis and the object end up. Built against an installed toho (find_package) or a source tree
// (add_subdirectory): see CMakeLists.txt beside it.
#include <cstdio>
#include <cstring>
#include <exception>
#include <memory>

#include "toho/toho.hpp"

int main(int argc, char** argv) {
  try {
    const bool vulkan = argc > 1 && std::strcmp(argv[1], "--vulkan") == 0;
    std::unique_ptr<toho::Context> context;
    std::unique_ptr<toho::Backend> backend;
    if (vulkan) {
      context = toho::Context::create();
      backend = toho::make_vulkan_backend(*context);
    } else {
      backend = toho::make_cpu_backend();
    }
    const toho::Model model = toho::load_default_model();
    const toho::Generator generator(*backend, model, toho::procedural_body());

    toho::GenerateRequest request;
    request.task = model.manifest.tasks.front();
    request.object = std::make_shared<toho::ObjectShape>(toho::builtin_object("box"));
    request.object_translation = {0.0f, 0.8f, 1.2f};
    request.seed = 1;
    const toho::GeneratedMotion motion = generator.generate({&request, 1}).front();
    if (!motion.error.empty()) {
      std::fprintf(stderr, "hello_generate: %s\n", motion.error.c_str());
      return 1;
    }
    const float* pelvis = &motion.translation[3ull * (motion.frames - 1)];
    const float* object = &motion.object_translation[3ull * (motion.frames - 1)];
    std::printf(
        "toho %s on %s: '%s', %u frames over %.2f s; pelvis ends at (%.3f, %.3f, %.3f), object at (%.3f, %.3f, %.3f)\n",
        toho::version(), backend->name().c_str(), request.task.c_str(), motion.frames,
        static_cast<double>(motion.time.back()), static_cast<double>(pelvis[0]), static_cast<double>(pelvis[1]),
        static_cast<double>(pelvis[2]), static_cast<double>(object[0]), static_cast<double>(object[1]),
        static_cast<double>(object[2]));
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "hello_generate: %s\n", e.what());
    return 1;
  }
}
