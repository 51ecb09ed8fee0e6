// Motion inbetweening throughput on both backends, as JSON on stdout.
//
//   inbetween_bench --model FILE [--batches 1,64,1024] [--frames 64,512] [--repeats N] [--backends cpu,vulkan]
//
// For each batch size B and frame count T: B segments with random keyframes, a uniform τ of T
// frames each; the time of each phase (hypernetwork, FMM synthesis, INR layers, output
// assembly), frames/s end to end and for evaluation alone (weights resident, as when
// upsampling), and GFLOP/s. bench/compare_inbetween.sh runs it beside the PyTorch reference.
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

std::vector<toho::SegmentKeyframes> random_segments(uint32_t count, uint32_t joints) {
  std::mt19937 rng(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  std::vector<toho::SegmentKeyframes> segments(count);
  for (auto& s : segments) {
    for (auto* pose : {&s.start_pose, &s.end_pose}) {
      for (uint32_t j = 0; j < 6 * joints; ++j) pose->push_back(u(rng));
    }
    for (int c = 0; c < 3; ++c) s.start_translation[c] = 2 * u(rng), s.end_translation[c] = 2 * u(rng);
  }
  return segments;
}

double inr_flops_per_frame(const toho::ModelManifest& m) {
  const double g = m.time_embedding_size(), w = m.inr_width;
  return 2.0 * (g * w + (m.inr_layers - 1) * (w + g) * w + (w + g) * m.inr_output());
}

double hypernetwork_flops_per_sequence(const toho::ModelManifest& m) {
  const double hh = m.hyper_hidden;
  return 2.0 * (m.inbetween_input() * hh + m.hyper_res_blocks * hh * hh + hh * static_cast<double>(m.connector_size()));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string model_path;
    std::vector<uint32_t> batches{1, 64, 1024}, frames{64, 512};
    std::vector<std::string> backends{"cpu", "vulkan"};
    int repeats = 2;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (i + 1 >= argc) throw toho::Error("inbetween_bench: " + arg + " needs a value");
      const std::string value = argv[++i];
      if (arg == "--model") {
        model_path = value;
      } else if (arg == "--batches") {
        batches = toho::bench::parse_counts(value, "inbetween_bench", "--batches");
      } else if (arg == "--frames") {
        frames = toho::bench::parse_counts(value, "inbetween_bench", "--frames");
      } else if (arg == "--repeats") {
        repeats = std::max(1, std::stoi(value));
      } else if (arg == "--backends") {
        backends = toho::bench::parse_names(value);
      } else {
        throw toho::Error("inbetween_bench: unknown option '" + arg + "'");
      }
    }
    if (model_path.empty())
      throw toho::Error("inbetween_bench: --model FILE is required (toho init-weights makes one)");
    const toho::Model model = toho::load_model(model_path);
    const toho::ModelManifest& m = model.manifest;
    std::unique_ptr<toho::Context> context;
    nlohmann::json out;
    out["model"] = {{"file", model_path}, {"width", m.inr_width},           {"layers", m.inr_layers},
                    {"rank", m.fmm_rank}, {"hyper_hidden", m.hyper_hidden}, {"connector_size", m.connector_size()}};
    for (const auto& name : backends) {
      const std::unique_ptr<toho::Backend> backend = toho::bench::make_backend(name, context, "inbetween_bench");
      if (context) out["device"] = context->caps().name;
      toho::Inbetweener inbetweener(*backend, model);
      for (uint32_t b : batches) {
        const auto segments = random_segments(b, m.joints);
        for (uint32_t t : frames) {
          const std::vector<std::vector<float>> taus(b, toho::tau_uniform(t));
          toho::InbetweenProfile best{1e30, 1e30, 1e30, 1e30};
          double best_total = 1e30;
          for (int r = 0; r < repeats + 1; ++r) {  // the first run compiles pipelines and warms up
            toho::InbetweenProfile profile;
            const auto start = std::chrono::steady_clock::now();
            const toho::Motion motion = inbetweener.synthesize(segments, &profile);
            motion.evaluate(
                taus, toho::Motion::kDefaultChunkFrames, [](uint64_t, uint64_t, auto, auto, auto) {}, &profile);
            const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
            if (r == 0) continue;
            best_total = std::min(best_total, total);
            best.hypernetwork_seconds = std::min(best.hypernetwork_seconds, profile.hypernetwork_seconds);
            best.synthesis_seconds = std::min(best.synthesis_seconds, profile.synthesis_seconds);
            best.inr_seconds = std::min(best.inr_seconds, profile.inr_seconds);
            best.output_seconds = std::min(best.output_seconds, profile.output_seconds);
          }
          const double n = static_cast<double>(b) * t;
          out["results"].push_back({
              {"backend", name},
              {"batch", b},
              {"frames", t},
              {"seconds",
               {{"hypernetwork", best.hypernetwork_seconds},
                {"synthesis", best.synthesis_seconds},
                {"inr", best.inr_seconds},
                {"output", best.output_seconds},
                {"total", best_total}}},
              {"frames_per_second", n / best_total},
              {"evaluate_frames_per_second", n / (best.inr_seconds + best.output_seconds)},
              {"inr_gflops", n * inr_flops_per_frame(m) / best.inr_seconds * 1e-9},
              {"hypernetwork_gflops", b * hypernetwork_flops_per_sequence(m) / best.hypernetwork_seconds * 1e-9},
          });
          std::cerr << "inbetween_bench: " << name << " B=" << b << " T=" << t << " " << n / best_total
                    << " frames/s\n";
        }
      }
    }
    std::cout << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "inbetween_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
