// Frame-parallel upsampling: N resident motions evaluated at 30, 60, 120 and 240 fps and at a
// random τ vector per motion, on each backend, as JSON on stdout (docs/UPSAMPLING.md).
//
//   upsample_bench [--model FILE] [--motions 1,64,1024] [--schedules 30,60,120,240,random]
//                  [--backends cpu,vulkan] [--repeats N] [--keyframes-out FILE.npz]
//
// The motions: N requests like toho generate's default (the mug on a table ahead, moved about,
// each with its own seed), run once through stages 1 and 2 at 30 fps. Two figures per schedule:
//   evaluate      the segments' INRs synthesized once and kept on the backend (Motion), then only
//                 evaluated at the schedule's τ (Motion::evaluate in chunks, nothing kept): what
//                 upsampling costs once a motion is resident. The keyframes are the generated
//                 motions' own poses at the segment ends.
//   end_to_end    what `toho upsample` does per motion: stages 3 and 4 again from the motion's
//                 keyframes (Generator with GenerateRequest::keyframes, host assembly included)
//                 and the .npz written (to a temporary directory, removed), in groups of at most
//                 --group-frames frames so that memory stays bounded.
// Each schedule is one segment duration of 3.15 s (toho generate's default) at the rate:
// round(3.15 * F) + 1 frames per segment; "random" is 96 uniformly random τ per segment.
// --keyframes-out writes the evaluate keyframes for python/bench_upsample.py (PyTorch, the same
// motions); bench/compare_upsample.sh runs both in one go.
#include <unistd.h>
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "bench/bench_args.hpp"
#include "toho/toho.hpp"

namespace {

constexpr double kSegmentSeconds = 3.15;
constexpr uint32_t kRandomFrames = 96;

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point start) { return std::chrono::duration<double>(Clock::now() - start).count(); }

std::vector<float> stand_pose_6d() {
  const std::vector<float> m = toho::preset_pose("stand");
  std::vector<float> out;
  for (size_t j = 0; j < m.size() / 9; ++j) out.insert(out.end(), m.begin() + 9 * j, m.begin() + 9 * j + 6);
  return out;
}

// N requests around the default one: the mug within reach of the table's edge, tasks in turn.
std::vector<toho::GenerateRequest> make_requests(const toho::ModelManifest& m, uint32_t count,
                                                 const std::shared_ptr<const toho::ObjectShape>& mug) {
  std::mt19937 rng(21);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  const std::vector<float> stand = stand_pose_6d();
  std::vector<toho::GenerateRequest> requests(count);
  for (uint32_t i = 0; i < count; ++i) {
    toho::GenerateRequest& q = requests[i];
    q.task = m.tasks[i % m.tasks.size()];
    q.object = mug;
    q.object_translation = {-0.15f + 0.3f * u(rng), 0.92f, 1.6f + 0.4f * u(rng)};
    q.start_pose = stand;
    q.start_translation = {0.0f, 0.96f, 0.0f};  // the procedural body standing on y = 0 (toho generate's)
    q.seed = i;
    q.stream = 0;
    q.approach.duration_seconds = q.manipulation.duration_seconds = kSegmentSeconds;
    q.approach.tau = q.manipulation.tau = toho::tau_from_duration(kSegmentSeconds, 30.0);
  }
  return requests;
}

std::vector<float> schedule_tau(const std::string& schedule, std::mt19937& rng) {
  if (schedule != "random") return toho::tau_from_duration(kSegmentSeconds, std::stod(schedule));
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  std::vector<float> tau(kRandomFrames);
  for (auto& t : tau) t = u(rng);
  return tau;
}

// The segments' end poses of a generated motion (world frame): realistic keyframes for the
// resident INRs (the evaluation's cost does not depend on them).
std::vector<toho::SegmentKeyframes> segment_keyframes(const std::vector<toho::GeneratedMotion>& motions) {
  std::vector<toho::SegmentKeyframes> segments;
  for (const auto& g : motions) {
    uint32_t touch = 0;
    while (touch + 1 < g.frames && g.segment[touch + 1] == 0) ++touch;
    const uint32_t ends[3] = {0, touch, g.frames - 1};
    for (int s = 0; s < 2; ++s) {
      toho::SegmentKeyframes k;
      const uint32_t a = ends[s], b = ends[s + 1];
      k.start_pose.assign(g.pose_6d.begin() + 330ll * a, g.pose_6d.begin() + 330ll * (a + 1));
      k.end_pose.assign(g.pose_6d.begin() + 330ll * b, g.pose_6d.begin() + 330ll * (b + 1));
      std::copy_n(g.translation.begin() + 3ll * a, 3, k.start_translation.begin());
      std::copy_n(g.translation.begin() + 3ll * b, 3, k.end_translation.begin());
      segments.push_back(std::move(k));
    }
  }
  return segments;
}

void write_keyframes(const std::filesystem::path& path, const std::vector<toho::SegmentKeyframes>& segments) {
  std::vector<float> start, end, t_start, t_end;
  for (const auto& k : segments) {
    start.insert(start.end(), k.start_pose.begin(), k.start_pose.end());
    end.insert(end.end(), k.end_pose.begin(), k.end_pose.end());
    t_start.insert(t_start.end(), k.start_translation.begin(), k.start_translation.end());
    t_end.insert(t_end.end(), k.end_translation.begin(), k.end_translation.end());
  }
  const uint64_t n = segments.size();
  toho::NpzWriter npz(path);
  npz.add("start_pose", std::vector<uint64_t>{n, 330}, start);
  npz.add("end_pose", std::vector<uint64_t>{n, 330}, end);
  npz.add("start_translation", std::vector<uint64_t>{n, 3}, t_start);
  npz.add("end_translation", std::vector<uint64_t>{n, 3}, t_end);
  npz.commit();
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string model_path, keyframes_out;
    std::vector<uint32_t> motion_counts{1, 64, 1024};
    std::vector<std::string> schedules{"30", "60", "120", "240", "random"};
    std::vector<std::string> backends{"cpu", "vulkan"};
    int repeats = 2;
    uint64_t group_frames = 200000;
    for (int i = 1; i < argc; ++i) {
      const std::string arg = argv[i];
      if (i + 1 >= argc) throw toho::Error("upsample_bench: " + arg + " needs a value");
      const std::string value = argv[++i];
      if (arg == "--model") {
        model_path = value;
      } else if (arg == "--motions") {
        motion_counts = toho::bench::parse_counts(value, "upsample_bench", "--motions");
      } else if (arg == "--schedules") {
        schedules = toho::bench::parse_names(value);
        for (const auto& s : schedules) {
          if (s != "random") toho::bench::parse_counts(s, "upsample_bench", "--schedules");  // throws unless a rate
        }
      } else if (arg == "--backends") {
        backends = toho::bench::parse_names(value);
      } else if (arg == "--repeats") {
        repeats = static_cast<int>(toho::bench::parse_counts(value, "upsample_bench", "--repeats").at(0));
      } else if (arg == "--group-frames") {
        group_frames = toho::bench::parse_counts(value, "upsample_bench", "--group-frames").at(0);
      } else if (arg == "--keyframes-out") {
        keyframes_out = value;
      } else {
        throw toho::Error("upsample_bench: unknown option '" + arg + "'");
      }
    }
    const toho::Model model = model_path.empty() ? toho::load_default_model() : toho::load_model(model_path);
    const auto mug = std::make_shared<const toho::ObjectShape>(toho::builtin_object("mug"));
    const uint32_t most = *std::max_element(motion_counts.begin(), motion_counts.end());
    const std::vector<toho::GenerateRequest> requests = make_requests(model.manifest, most, mug);

    nlohmann::json out;
    out["bench"] = "upsample_bench";
    out["cpu"] = toho::bench::host_cpu();
    out["model"] = model_path.empty() ? std::string(toho::default_model_name()) + " (embedded)" : model_path;
    out["segment_seconds"] = kSegmentSeconds;
    out["random_frames_per_segment"] = kRandomFrames;
    out["repeats"] = repeats;
    out["results"] = nlohmann::json::array();
    const auto work = std::filesystem::temp_directory_path() / ("upsample_bench_" + std::to_string(::getpid()));
    std::filesystem::create_directories(work);
    std::unique_ptr<toho::Context> context;
    for (const auto& name : backends) {
      const std::unique_ptr<toho::Backend> backend = toho::bench::make_backend(name, context, "upsample_bench");
      const std::string device = name == "vulkan" ? "vulkan (" + context->caps().name + ")" : backend->name();
      const toho::Generator generator(*backend, model, toho::procedural_body());
      const toho::Inbetweener inbetweener(*backend, model);
      // Stages 1 and 2 once, at 30 fps: the motions' keyframes.
      const std::vector<toho::GeneratedMotion> base = generator.generate(requests);
      for (const auto& g : base) {
        if (!g.error.empty()) throw toho::Error("upsample_bench: " + g.error);
      }
      const std::vector<toho::SegmentKeyframes> all_segments = segment_keyframes(base);
      if (!keyframes_out.empty() && name == backends.front()) write_keyframes(keyframes_out, all_segments);
      for (uint32_t n : motion_counts) {
        const std::span<const toho::SegmentKeyframes> segments(all_segments.data(), 2ull * n);
        const toho::Motion motion = inbetweener.synthesize(segments);
        for (const auto& schedule : schedules) {
          std::mt19937 rng(7);
          std::vector<std::vector<float>> taus;
          for (uint32_t s = 0; s < 2 * n; ++s) taus.push_back(schedule_tau(schedule, rng));
          uint64_t frames = 0;
          for (const auto& t : taus) frames += t.size();
          // Evaluate only: best of the repeats after a warm-up.
          const auto sink = [](uint64_t, uint64_t, std::span<const float>, std::span<const float>,
                               std::span<const float>) {};
          motion.evaluate(taus, toho::Motion::kDefaultChunkFrames, sink);
          double evaluate = 1e30;
          for (int r = 0; r < repeats; ++r) {
            const auto start = Clock::now();
            motion.evaluate(taus, toho::Motion::kDefaultChunkFrames, sink);
            evaluate = std::min(evaluate, seconds_since(start));
          }
          // End to end: stages 3 and 4 from the keyframes, the host's frames, the .npz written.
          std::vector<toho::GenerateRequest> again(requests.begin(), requests.begin() + n);
          for (uint32_t i = 0; i < n; ++i) {
            again[i].keyframes = base[i].keyframes;
            again[i].object.reset();
            again[i].approach.tau = taus[2 * i];
            std::sort(again[i].approach.tau.begin(), again[i].approach.tau.end());
            again[i].manipulation.tau = taus[2 * i + 1];
            std::sort(again[i].manipulation.tau.begin(), again[i].manipulation.tau.end());
          }
          const uint64_t per_motion = frames / n;
          const size_t group =
              static_cast<size_t>(std::max<uint64_t>(1, group_frames / std::max<uint64_t>(per_motion, 1)));
          double end_to_end = 1e30;
          uint64_t written = 0;
          for (int r = 0; r < repeats; ++r) {
            written = 0;
            const auto start = Clock::now();
            for (size_t first = 0; first < again.size(); first += group) {
              const size_t count = std::min(group, again.size() - first);
              const auto motions = generator.generate(std::span(again).subspan(first, count));
              for (size_t i = 0; i < count; ++i) {
                const toho::GeneratedMotion& g = motions[i];
                if (!g.error.empty()) throw toho::Error("upsample_bench: " + g.error);
                toho::MotionExportInput input;
                input.motion = &g;
                input.body = &toho::procedural_body();
                input.betas = again[first + i].betas;
                input.name = "motion";
                const auto path = work / "motion.npz";
                toho::write_amass_npz(path, input, schedule == "random" ? 30.0 : std::stod(schedule));
                std::filesystem::remove(path);
                written += g.frames;
              }
            }
            end_to_end = std::min(end_to_end, seconds_since(start));
          }
          nlohmann::json row = {{"device", device},
                                {"backend", name},
                                {"motions", n},
                                {"schedule", schedule == "random" ? "random" : schedule + "fps"},
                                {"frames", frames},
                                {"evaluate_seconds", evaluate},
                                {"evaluate_frames_per_second", static_cast<double>(frames) / evaluate},
                                {"end_to_end_frames", written},
                                {"end_to_end_seconds", end_to_end},
                                {"end_to_end_frames_per_second", static_cast<double>(written) / end_to_end}};
          std::cerr << "upsample_bench: " << device << " " << n << " motions " << row["schedule"].get<std::string>()
                    << ": evaluate " << static_cast<uint64_t>(static_cast<double>(frames) / evaluate)
                    << " frames/s, end to end " << static_cast<uint64_t>(static_cast<double>(written) / end_to_end)
                    << " frames/s\n";
          out["results"].push_back(row);
        }
      }
    }
    std::filesystem::remove_all(work);
    std::cout << out.dump(2) << "\n";
    return 0;
  } catch (const std::exception& e) {
    std::cerr << "upsample_bench: " << e.what() << "\n";
    return 1;
  }
}
