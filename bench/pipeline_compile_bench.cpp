// Cold compile time of every pipeline the Vulkan backend can create, as JSON on stdout.
//
//   pipeline_compile_bench [--warm] [--only SUBSTRING,...] [--tiles MxN,...]
//
// The pipelines are runtime::vulkan_backend_pipelines(caps): every kernel with every
// specialization its plans can pick on this device. Each is created on its own and dispatched
// once (lavapipe makes NIR at vkCreateComputePipelines and runs LLVM at the first dispatch), and
// both are timed together: wall and process CPU seconds (the driver compiles on the calling
// thread; CPU time is the steadier figure on a loaded machine). Cold by default: Mesa's shader
// cache is pointed at a new empty folder (MESA_SHADER_CACHE_DIR) before the device is made and
// removed afterwards; --warm keeps the caller's cache. --only keeps the pipelines whose key or
// variant contains one of the SUBSTRINGs. --tiles adds the register-tile kernels (linear and
// INR layer, vec4 loads) at other tile sizes, to see what a tile costs to compile.
// A benchmark, not a test: it asserts nothing.
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "bench/bench_args.hpp"
#include "engine/command_stream.hpp"
#include "engine/device.hpp"
#include "runtime/backends/vulkan/pipeline_catalog.hpp"
#include "runtime/ops/inr/inr_plan.hpp"
#include "toho/toho.hpp"
#include "toho_kernels/shaders.hpp"

namespace {

double process_cpu_seconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

std::vector<std::pair<uint32_t, uint32_t>> parse_tiles(const std::string& text) {
  std::vector<std::pair<uint32_t, uint32_t>> tiles;
  for (const std::string& item : toho::bench::parse_names(text)) {
    const auto x = item.find('x');
    if (x == std::string::npos) throw toho::Error("pipeline_compile_bench: --tiles wants MxN,..., not '" + text + "'");
    const auto m = toho::bench::parse_counts(item.substr(0, x), "pipeline_compile_bench", "--tiles");
    const auto n = toho::bench::parse_counts(item.substr(x + 1), "pipeline_compile_bench", "--tiles");
    tiles.emplace_back(m.at(0), n.at(0));
  }
  return tiles;
}

// The register-tile kernels at tile `m` x `n` (not necessarily what the plans pick).
std::vector<toho::runtime::PipelineEntry> tile_entries(const toho::DeviceCaps& caps, uint32_t m, uint32_t n) {
  using namespace toho::runtime;
  std::vector<PipelineEntry> entries;
  toho::LinearParams lp;
  lp.rows = 1, lp.in_features = 4, lp.out_features = 1;
  const LinearPlan plan = plan_linear(caps, toho::LinearVariant::register_tile, {m, n, 0}, lp);
  const std::string tile = std::to_string(m) + "x" + std::to_string(n);
  entries.push_back({plan.shader, plan.interface, plan.constants, "--tiles " + tile + " vec4"});
  InrLayerTiling inr = inr_layer_tiling(caps);
  inr.tile_m = m, inr.tile_n = n;
  entries.push_back({&toho::kernels::inr_layer,
                     {6, sizeof(InrLayerPushConstants)},
                     inr_layer_constants(inr, true),
                     "--tiles " + tile + " vec4"});
  return entries;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    bool warm = false;
    std::vector<std::string> only;
    std::vector<std::pair<uint32_t, uint32_t>> tiles;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (arg == "--warm") {
        warm = true;
        continue;
      }
      if (i + 1 >= argc) throw toho::Error("pipeline_compile_bench: " + arg + " needs a value");
      const std::string value = argv[++i];
      if (arg == "--only") {
        only = toho::bench::parse_names(value);
      } else if (arg == "--tiles") {
        tiles = parse_tiles(value);
      } else {
        throw toho::Error("pipeline_compile_bench: unknown option '" + arg + "'");
      }
    }
    std::filesystem::path cache_dir;
    if (!warm) {
      std::string pattern = (std::filesystem::temp_directory_path() / "toho-cold-cache-XXXXXX").string();
      if (mkdtemp(pattern.data()) == nullptr) throw toho::Error("pipeline_compile_bench: cannot make a cache folder");
      cache_dir = pattern;
      setenv("MESA_SHADER_CACHE_DIR", cache_dir.c_str(), 1);
    }
    nlohmann::json out;
    {
      const auto context = toho::Context::create();
      toho::engine::Device& device = toho::engine::device_of(*context);
      const toho::DeviceCaps& caps = device.caps();
      auto entries = toho::runtime::vulkan_backend_pipelines(caps);
      for (const auto& [m, n] : tiles) {
        for (auto& e : tile_entries(caps, m, n)) entries.push_back(std::move(e));
      }
      out["cpu"] = toho::bench::host_cpu();
      out["device"] = caps.name;
      out["driver"] = caps.driver_name + " " + caps.driver_info;
      out["shader_cache"] = warm ? "warm (the caller's)" : "cold (a new empty MESA_SHADER_CACHE_DIR)";
      toho::engine::CommandStream stream(device);
      std::vector<toho::engine::BufferBinding> bindings;
      for (uint32_t i = 0; i < caps.max_storage_buffers_per_stage && i < 32; ++i)
        bindings.push_back({device.tensor_arena()->allocate(4096), true});
      for (const auto& b : bindings) {
        if (!b.slice.mapped) throw toho::Error("pipeline_compile_bench: needs a device with host-mapped tensors");
        std::memset(b.slice.mapped + b.slice.offset, 0, b.slice.size);
      }
      const std::vector<std::byte> push(caps.max_push_constants_bytes);
      double total_wall = 0.0, total_cpu = 0.0, worst = 0.0;
      std::string worst_key;
      for (const auto& entry : entries) {
        const std::string key = entry.key();
        if (!only.empty() && std::none_of(only.begin(), only.end(), [&](const std::string& s) {
              return (key + " " + entry.variant).find(s) != std::string::npos;
            }))
          continue;
        // lavapipe translates SPIR-V to NIR when the pipeline is made and compiles it with LLVM
        // at the first dispatch: both count. The dispatch is one workgroup with zero push
        // constants on zeroed buffers: every kernel finds nothing to do (zero rows, pieces,
        // requests) and returns.
        const double cpu0 = process_cpu_seconds();
        const auto wall0 = std::chrono::steady_clock::now();
        const auto& pipeline = device.pipelines().get(*entry.shader, entry.interface, entry.constants);
        const double create_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        stream.dispatch(pipeline, std::span(bindings.data(), entry.interface.storage_buffers),
                        std::span(push.data(), entry.interface.push_constant_bytes), {1, 1, 1});
        stream.submit_and_wait();
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
        const double cpu = process_cpu_seconds() - cpu0;
        total_wall += wall, total_cpu += cpu;
        if (wall > worst) worst = wall, worst_key = key;
        // A second dispatch: what is left once the pipeline is compiled (near zero).
        const auto again0 = std::chrono::steady_clock::now();
        stream.dispatch(pipeline, std::span(bindings.data(), entry.interface.storage_buffers),
                        std::span(push.data(), entry.interface.push_constant_bytes), {1, 1, 1});
        stream.submit_and_wait();
        const double again = std::chrono::duration<double>(std::chrono::steady_clock::now() - again0).count();
        out["pipelines"].push_back({{"kernel", entry.shader->name},
                                    {"variant", entry.variant},
                                    {"key", key},
                                    {"spirv_words", entry.shader->word_count},
                                    {"seconds", wall},
                                    {"cpu_seconds", cpu},
                                    {"create_seconds", create_wall},
                                    {"second_dispatch_seconds", again}});
        std::cerr << "pipeline_compile_bench: " << key << " " << wall << " s (" << cpu << " s CPU; created in "
                  << create_wall << " s, second dispatch " << again << " s)\n";
      }
      out["pipeline_count"] = out["pipelines"].size();
      out["total_seconds"] = total_wall;
      out["total_cpu_seconds"] = total_cpu;
      out["worst"] = {{"key", worst_key}, {"seconds", worst}};
      for (const auto& b : bindings) device.tensor_arena()->release(b.slice);
    }
    if (!cache_dir.empty()) std::filesystem::remove_all(cache_dir);
    std::cout << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "pipeline_compile_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
