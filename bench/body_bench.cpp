// Body forward pass throughput (FK + LBS, SMPL-X style) on both backends, as JSON on stdout.
//
//   body_bench [--body procedural|SMPLX_*.npz] [--batches 1,64,1024] [--frames 64]
//              [--targets markers,mesh] [--repeats N] [--backends cpu,vulkan]
//
// For each batch B of sequences with T frames each (random poses), and each target: the
// markers (the 14 stage-4/contact markers: FK + pose correctives of those vertices + LBS) or
// the full mesh. Frames are processed in chunks that fit one op's tensor limit, the way a
// caller must on lavapipe (128 MiB per binding). Timed: everything recorded on the device and
// finished, the shape blend included, host upload of the poses excluded.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "bench/bench_args.hpp"
#include "toho/toho.hpp"

namespace {

// Rotations of up to 0.6 rad about random axes, row-major.
std::vector<float> random_rotations(size_t count, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<float> out;
  out.reserve(count * 9);
  for (size_t i = 0; i < count; ++i) {
    double x = u(rng), y = u(rng), z = u(rng);
    const double n = std::sqrt(x * x + y * y + z * z) + 1e-12;
    x /= n, y /= n, z /= n;
    const double a = 0.6 * u(rng), c = std::cos(a), s = std::sin(a), t = 1 - c;
    const double r[9] = {t * x * x + c,     t * x * y - s * z, t * x * z + s * y, t * x * y + s * z, t * y * y + c,
                         t * y * z - s * x, t * x * z - s * y, t * y * z + s * x, t * z * z + c};
    out.insert(out.end(), r, r + 9);
  }
  return out;
}

struct Chunk {
  uint32_t first_sequence, sequences;
};

// Sequences per chunk such that every tensor of the chunk stays within `budget` bytes.
uint32_t sequences_per_chunk(uint64_t budget, uint32_t frames, uint32_t vertices, uint32_t batch) {
  const uint64_t per_sequence = uint64_t{frames} * std::max<uint64_t>(vertices * 3ull, toho::kPoseFeatures) * 4;
  return static_cast<uint32_t>(std::clamp<uint64_t>(budget / per_sequence, 1, batch));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string body_source = "procedural";
    std::vector<uint32_t> batches{1, 64, 1024}, frame_counts{64};
    std::vector<std::string> backends{"cpu", "vulkan"}, targets{"markers", "mesh"};
    int repeats = 2;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (i + 1 >= argc) throw toho::Error("body_bench: " + arg + " needs a value");
      const std::string value = argv[++i];
      if (arg == "--body") {
        body_source = value;
      } else if (arg == "--batches") {
        batches = toho::bench::parse_counts(value, "body_bench", "--batches");
      } else if (arg == "--frames") {
        frame_counts = toho::bench::parse_counts(value, "body_bench", "--frames");
      } else if (arg == "--repeats") {
        repeats = std::max(1, std::stoi(value));
      } else if (arg == "--backends") {
        backends = toho::bench::parse_names(value);
      } else if (arg == "--targets") {
        targets = toho::bench::parse_names(value);
      } else {
        throw toho::Error("body_bench: unknown option '" + arg + "'");
      }
    }
    toho::BodyModel loaded;
    if (body_source != "procedural") loaded = toho::load_smplx(body_source);
    const toho::BodyModel& body = body_source == "procedural" ? toho::procedural_body() : loaded;

    nlohmann::json out;
    out["body"] = {{"source", body_source},
                   {"vertices", body.vertex_count},
                   {"markers", body.markers.vertices().size()},
                   {"pose_correctives", !body.posedirs.empty()}};
    std::unique_ptr<toho::Context> context;
    for (const auto& name : backends) {
      const std::unique_ptr<toho::Backend> backend = toho::bench::make_backend(name, context, "body_bench");
      if (context) out["device"] = context->caps().name;
      const toho::BodyRig rig(*backend, body);
      for (const auto& target : targets) {
        if (target != "markers" && target != "mesh")
          throw toho::Error("body_bench: unknown target '" + target + "' (markers, mesh)");
        const bool mesh = target == "mesh";
        const uint32_t vertices = mesh ? body.vertex_count : rig.marker_count();
        for (uint32_t batch : batches) {
          for (uint32_t frames : frame_counts) {
            const uint32_t per_chunk = sequences_per_chunk(
                std::min<uint64_t>(backend->max_op_tensor_bytes(), 64ull << 20), frames, vertices, batch);
            std::mt19937 rng(batch * 131 + frames);
            std::uniform_real_distribution<float> u(-1.0f, 1.0f);
            const uint32_t rows = per_chunk * frames;
            auto upload = [&](std::span<const float> values) {
              toho::Tensor t = backend->create_tensor(values.size());
              backend->write(t, values);
              return t;
            };
            std::vector<float> betas(size_t{per_chunk} * toho::kBodyShapes), translations(size_t{rows} * 3);
            for (auto& b : betas) b = u(rng);
            for (auto& t : translations) t = u(rng);
            const toho::Tensor betas_t = upload(betas), translations_t = upload(translations);
            const toho::Tensor rotations_t = upload(random_rotations(size_t{rows} * toho::kBodyJoints, rng));
            std::vector<toho::FramePiece> pieces;
            for (uint32_t s = 0; s < per_chunk; ++s) pieces.push_back({s, s * frames, frames});
            double best = 1e30;
            for (int r = 0; r < repeats + 1; ++r) {  // the first run compiles pipelines and warms up
              backend->finish();
              const auto start = std::chrono::steady_clock::now();
              for (uint32_t done = 0; done < batch; done += per_chunk) {
                const uint32_t sequences = std::min(per_chunk, batch - done);
                const toho::BodyShapes shapes = rig.shape(betas_t, sequences, mesh);
                const toho::BodyFrames posed = rig.pose(shapes, std::span(pieces).first(sequences), sequences * frames,
                                                        rotations_t, translations_t, {!mesh, mesh});
                backend->finish();
              }
              const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
              if (r > 0) best = std::min(best, seconds);
            }
            const double n = static_cast<double>(batch) * frames;
            out["results"].push_back({{"backend", name},
                                      {"target", target},
                                      {"batch", batch},
                                      {"frames", frames},
                                      {"vertices", vertices},
                                      {"sequences_per_chunk", per_chunk},
                                      {"seconds", best},
                                      {"frames_per_second", n / best},
                                      {"vertices_per_second", n * vertices / best}});
            std::cerr << "body_bench: " << name << " " << target << " B=" << batch << " T=" << frames << " " << n / best
                      << " frames/s\n";
          }
        }
      }
    }
    std::cout << out.dump(2) << "\n";
  } catch (const std::exception& e) {
    std::cerr << "body_bench: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
