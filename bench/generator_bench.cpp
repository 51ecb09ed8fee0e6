// The whole request end to end (stages 1-4), both backends, as JSON on stdout.
//
//   generator_bench --model FILE [--requests 1,64,1024] [--frames 64] [--repeats N] [--backends cpu,vulkan]
//
// For each batch size N: N requests (alternating tasks, the built-in mug, random start
// states), each with an approach and a manipulation of `frames` uniform frames. Reported:
// requests/s and frames/s end to end (one submit per chunk), the split per stage from a
// separate profiled run (each stage then ends with a finish()), and the latency of one request.
#include <algorithm>
#include <chrono>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.hpp"
#include "toho/toho.hpp"

namespace {

std::vector<toho::GenerateRequest> make_requests(const toho::ModelManifest& m, uint32_t count, uint32_t frames,
                                                 const std::shared_ptr<const toho::ObjectShape>& object) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<toho::GenerateRequest> requests(count);
  for (uint32_t i = 0; i < count; ++i) {
    auto& q = requests[i];
    q.task = m.tasks[i % m.tasks.size()];
    q.object = object;
    q.object_translation = {0.3f * u(rng), 0.85f, 0.45f};
    for (auto& b : q.betas) b = u(rng);
    q.start_translation = {u(rng), 0.0f, u(rng)};
    q.seed = i;
    q.approach.tau = toho::tau_uniform(frames);
    q.manipulation.tau = toho::tau_uniform(frames);
  }
  return requests;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string model_path;
    std::vector<uint32_t> batches{1, 64, 1024};
    std::vector<std::string> backends{"cpu", "vulkan"};
    uint32_t frames = 64;
    int repeats = 2;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (i + 1 >= argc) throw toho::Error("generator_bench: " + arg + " needs a value");
      const std::string value = argv[++i];
      if (arg == "--model") {
        model_path = value;
      } else if (arg == "--requests") {
        batches = toho::bench::parse_counts(value, "generator_bench", "--requests");
      } else if (arg == "--frames") {
        frames = toho::bench::parse_counts(value, "generator_bench", "--frames").at(0);
      } else if (arg == "--repeats") {
        repeats = std::max(1, std::stoi(value));
      } else if (arg == "--backends") {
        backends = toho::bench::parse_names(value);
      } else {
        throw toho::Error("generator_bench: unknown option '" + arg + "'");
      }
    }
    if (model_path.empty())
      throw toho::Error("generator_bench: --model FILE is required (toho init-weights makes one)");
    const toho::Model model = toho::load_model(model_path);
    const auto object = std::make_shared<const toho::ObjectShape>(toho::builtin_object("mug"));
    std::unique_ptr<toho::Context> context;
    nlohmann::json out;
    out["model"] = {
        {"file", model_path}, {"inr_width", model.manifest.inr_width}, {"hyper_hidden", model.manifest.hyper_hidden}};
    out["frames_per_segment"] = frames;
    out["cpu"] = toho::bench::host_cpu();
    for (const auto& name : backends) {
      const std::unique_ptr<toho::Backend> backend = toho::bench::make_backend(name, context, "generator_bench");
      if (context) out["device"] = context->caps().name;
      const toho::Generator generator(*backend, model, toho::procedural_body());
      for (uint32_t n : batches) {
        const auto requests = make_requests(model.manifest, n, frames, object);
        // Stage 5 on (toho generate's default) and off, alternating within one run so that the
        // ratio is measured under the same load (this machine is shared).
        double best = 1e30, best_raw = 1e30;
        toho::GenerateStats stats;
        uint64_t output_frames = 0;
        toho::GenerateOptions raw;
        raw.refine = false;
        for (int r = 0; r < repeats + 1; ++r) {  // the first run compiles pipelines and warms up
          const auto motions = generator.generate(requests, {}, &stats);
          toho::GenerateStats raw_stats;
          generator.generate(requests, raw, &raw_stats);
          if (r == 0) {
            for (const auto& g : motions) {
              if (!g.error.empty()) throw toho::Error(g.error);
              output_frames += g.frames;
            }
            continue;
          }
          best = std::min(best, stats.seconds);
          best_raw = std::min(best_raw, raw_stats.seconds);
        }
        toho::GenerateOptions profiled;
        profiled.profile_stages = true;
        toho::GenerateStats split;
        generator.generate(requests, profiled, &split);
        out["results"].push_back({{"backend", name},
                                  {"requests", n},
                                  {"chunks", stats.chunks},
                                  {"seconds", best},
                                  {"requests_per_second", n / best},
                                  {"frames_per_second", static_cast<double>(output_frames) / best},
                                  {"seconds_refine_off", best_raw},
                                  {"refinement_cost", best / best_raw - 1.0},
                                  {"profiled_seconds",
                                   {{"stage1_object_sampler", split.stage_seconds[0]},
                                    {"stage2_bps_goal_net", split.stage_seconds[1]},
                                    {"stage3_inbetweening", split.stage_seconds[2]},
                                    {"stage4_markers_object", split.stage_seconds[3]},
                                    {"stage5_refinement", split.stage_seconds[4]},
                                    {"read_back_and_output", split.output_seconds},
                                    {"total", split.seconds}}}});
        std::cerr << "generator_bench: " << name << " N=" << n << " " << n / best << " requests/s, "
                  << static_cast<double>(output_frames) / best << " frames/s, refinement +"
                  << 100.0 * (best / best_raw - 1.0) << "%\n";
      }
    }
    std::cout << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "generator_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
