// Linear-layer throughput on both backends, as JSON on stdout.
//
//   linear_bench [--repeats N] [--sweep [MxNxW,...]]
//
// Shapes: the INR layer (256 items x 64 rows x 273 -> 256, one weight matrix per item, rows
// padded to 276 for vec4 loads) and a shared-weight layer (4096 rows x 512 -> 512). Each
// figure is reported as GFLOP/s, as a fraction of the device's FMA peak (the probe shader),
// and as a fraction of a plain Eigen GEMM of the same size on the same machine. --sweep also
// times register-tile configurations (tile rows x tile columns x workgroup size) on the INR
// shape: the given list, or a default grid. A benchmark, not a test: it
// asserts nothing.
#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "bench/fma_peak.hpp"
#include "cli/device_json.hpp"
#include "runtime/backends/vulkan/vulkan_backend.hpp"
#include "runtime/ops/linear/linear_check.hpp"
#include "toho/toho.hpp"

using toho::LinearParams;
using Clock = std::chrono::steady_clock;

namespace {

struct Shape {
  std::string name;
  LinearParams params;
};

std::vector<Shape> shapes() {
  LinearParams inr;
  inr.batch = 256, inr.rows = 64, inr.in_features = 273, inr.out_features = 256;
  inr.per_item_weights = inr.per_item_bias = true;
  inr.activation = toho::Activation::relu;
  inr.x_row_stride = inr.w_row_stride = 276;
  LinearParams shared;
  shared.batch = 1, shared.rows = 4096, shared.in_features = 512, shared.out_features = 512;
  shared.activation = toho::Activation::relu;
  return {{"inr_per_item_256x64x273x256", inr}, {"shared_4096x512x512", shared}};
}

// Best-of-`repeats` seconds of `run`, after one warm-up call.
template <typename F>
double best_seconds(int repeats, F&& run) {
  run();
  double best = 1e30;
  for (int r = 0; r < repeats; ++r) {
    const auto start = Clock::now();
    run();
    best = std::min(best, std::chrono::duration<double>(Clock::now() - start).count());
  }
  return best;
}

// Seconds per op of `backend` on `params`: `ops_per_submit` ops recorded, then one finish().
double time_backend(toho::Backend& backend, const LinearParams& params, int repeats, int ops_per_submit) {
  const auto layout = toho::resolve_linear_layout(params);
  const auto inputs = toho::runtime::random_linear_inputs(params, 7);
  toho::Tensor x = backend.create_tensor(layout.x_elements), w = backend.create_tensor(layout.w_elements),
               b = backend.create_tensor(layout.bias_elements), y = backend.create_tensor(layout.y_elements);
  backend.write(x, inputs.x);
  backend.write(w, inputs.weight);
  backend.write(b, inputs.bias);
  toho::LinearOperands ops{&x, &w, &b, nullptr, &y};
  return best_seconds(repeats,
                      [&] {
                        for (int i = 0; i < ops_per_submit; ++i) backend.linear(params, ops);
                        backend.finish();
                      }) /
         ops_per_submit;
}

// The plain Eigen baseline: dense column-major matrices, Y = X * W^T per item, Eigen's threads.
double time_plain_eigen(const LinearParams& p, int repeats) {
  const uint32_t weight_sets = p.per_item_weights ? p.batch : 1;
  std::vector<Eigen::MatrixXf> xs(p.batch, Eigen::MatrixXf::Random(p.rows, p.in_features));
  std::vector<Eigen::MatrixXf> ws(weight_sets, Eigen::MatrixXf::Random(p.out_features, p.in_features));
  std::vector<Eigen::MatrixXf> ys(p.batch, Eigen::MatrixXf(p.rows, p.out_features));
  return best_seconds(repeats, [&] {
    for (uint32_t b = 0; b < p.batch; ++b) ys[b].noalias() = xs[b] * ws[p.per_item_weights ? b : 0].transpose();
  });
}

nlohmann::json figure(double flops, double seconds, double peak, double eigen_gflops) {
  const double gflops = flops / seconds * 1e-9;
  nlohmann::json j = {{"gflops", gflops}, {"seconds", seconds}, {"fraction_of_probe_peak", gflops / peak}};
  if (eigen_gflops > 0) j["fraction_of_plain_eigen"] = gflops / eigen_gflops;
  return j;
}

}  // namespace

int main(int argc, char** argv) {
  int repeats = 5;
  bool sweep = false;
  std::vector<std::array<uint32_t, 3>> sweep_tiles;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--repeats" && i + 1 < argc) {
      repeats = std::max(1, std::stoi(argv[++i]));
    } else if (arg == "--sweep") {
      sweep = true;
      if (i + 1 < argc && std::isdigit(static_cast<unsigned char>(argv[i + 1][0]))) {
        std::stringstream list(argv[++i]);
        std::string item;
        while (std::getline(list, item, ',')) {
          std::array<uint32_t, 3> t{};
          if (std::sscanf(item.c_str(), "%ux%ux%u", &t[0], &t[1], &t[2]) != 3) {
            std::cerr << "linear_bench: --sweep item '" << item << "' is not MxNxW\n";
            return 2;
          }
          sweep_tiles.push_back(t);
        }
      }
    } else {
      std::cerr << "linear_bench: unknown argument '" << arg << "' (usage: linear_bench [--repeats N] [--sweep])\n";
      return 2;
    }
  }
  try {
    auto context = toho::Context::create();
    const auto peak = toho::bench::measure_fma_peak(*context, repeats);
    nlohmann::json out;
    out["device"] = toho::cli::device_json(context->caps());
    out["eigen_threads"] = Eigen::nbThreads();
    out["probe_peak_gflops"] = peak.gflops;
    auto cpu = toho::make_cpu_backend();
    for (const auto& shape : shapes()) {
      const double flops = toho::linear_flops(shape.params);
      const double eigen_gflops = flops / time_plain_eigen(shape.params, repeats) * 1e-9;
      nlohmann::json entry;
      entry["flops"] = flops;
      entry["plain_eigen"] = figure(flops, flops / eigen_gflops * 1e-9, peak.gflops, 0);
      entry["cpu_backend"] = figure(flops, time_backend(*cpu, shape.params, repeats, 1), peak.gflops, eigen_gflops);
      for (auto variant : {toho::LinearVariant::register_tile, toho::LinearVariant::shared_tile}) {
        toho::runtime::VulkanBackend vulkan(*context, {variant});
        const int ops_per_submit = variant == toho::LinearVariant::register_tile ? 4 : 1;
        entry["vulkan_" + toho::to_string(variant)] =
            figure(flops,
                   time_backend(vulkan, shape.params, variant == toho::LinearVariant::register_tile ? repeats : 1,
                                ops_per_submit),
                   peak.gflops, eigen_gflops);
      }
      out["shapes"][shape.name] = entry;
    }
    if (sweep) {
      const auto inr = shapes()[0];
      const double flops = toho::linear_flops(inr.params);
      if (sweep_tiles.empty()) {
        for (uint32_t tm : {4u, 8u, 16u}) {
          for (uint32_t tn : {8u, 16u, 32u}) sweep_tiles.push_back({tm, tn, 64});
        }
      }
      for (const auto& [tm, tn, wg] : sweep_tiles) {
        toho::runtime::LinearTiling tiling{tm, tn, wg};
        toho::runtime::VulkanBackend vulkan(*context, {toho::LinearVariant::register_tile}, tiling);
        const double seconds = time_backend(vulkan, inr.params, 2, 2);
        out["register_tile_sweep"].push_back(
            {{"tile_m", tm}, {"tile_n", tn}, {"workgroup", wg}, {"gflops", flops / seconds * 1e-9}});
      }
    }
    std::cout << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "linear_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
