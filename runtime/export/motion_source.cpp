// read_motion_source and resampled_tau (include/toho/motion_source.hpp): the inverse of the
// npz export's source_* keys, and the schedule an upsampled segment gets.
#include "toho/motion_source.hpp"

#include <cmath>
#include <string>

#include "toho/body.hpp"
#include "toho/error.hpp"
#include "toho/npz.hpp"
#include "toho/tau_schedule.hpp"

namespace toho {
namespace {

class SourceReader {
 public:
  explicit SourceReader(const std::filesystem::path& path) : path_(path), npz_(NpzReader::open(path)) {}

  std::string where(const std::string& key) const { return path_.string() + ": " + key; }

  void require(const std::string& key) {
    if (npz_.contains(key)) return;
    throw Error(where(key) +
                " is missing: this motion has no source, so it cannot be made again at other τ. "
                "Files from toho generate's .npz export have one (since source_version " +
                std::to_string(kMotionSourceVersion) + "); regenerate it with toho generate --format npz");
  }

  // The member's values, its shape checked against `shape` and every value finite.
  std::vector<float> floats(const std::string& key, std::span<const uint64_t> shape) {
    require(key);
    const NpyArray a = npz_.read(key);
    if (!std::equal(a.header.shape.begin(), a.header.shape.end(), shape.begin(), shape.end())) {
      throw Error(where(key) + " has shape " + npy_shape_string(a.header.shape) + ", expected " +
                  npy_shape_string(shape));
    }
    std::vector<float> v = npy_to_float(a, where(key));
    for (size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) throw Error(where(key) + ": value " + std::to_string(i) + " is not finite");
    }
    return v;
  }
  std::vector<double> doubles(const std::string& key, uint64_t count) {
    require(key);
    const NpyArray a = npz_.read(key);
    if (a.header.count() != count) {
      throw Error(where(key) + " has " + std::to_string(a.header.count()) + " values, expected " +
                  std::to_string(count));
    }
    std::vector<double> v = npy_to_double(a, where(key));
    for (double x : v) {
      if (!std::isfinite(x)) throw Error(where(key) + " holds a value that is not finite");
    }
    return v;
  }
  std::vector<int64_t> ints(const std::string& key, uint64_t count) {
    require(key);
    const NpyArray a = npz_.read(key);
    if (a.header.count() != count) {
      throw Error(where(key) + " has " + std::to_string(a.header.count()) + " values, expected " +
                  std::to_string(count));
    }
    return npy_to_int64(a, where(key));
  }
  std::string text(const std::string& key) {
    require(key);
    return npy_to_string(npz_.read(key), where(key));
  }
  bool has(const std::string& key) const { return npz_.contains(key); }
  // Dimension `index` of a member of `rank` dimensions, to check the others against.
  uint64_t dimension(const std::string& key, size_t rank, size_t index) {
    require(key);
    const NpyHeader h = npz_.header(key);
    if (h.shape.size() != rank) {
      throw Error(where(key) + " has shape " + npy_shape_string(h.shape) + ", expected " + std::to_string(rank) +
                  " dimensions");
    }
    if (h.shape[index] == 0) throw Error(where(key) + " is empty");
    return h.shape[index];
  }
  uint64_t leading(const std::string& key) { return dimension(key, 1, 0); }

 private:
  std::filesystem::path path_;
  NpzReader npz_;
};

}  // namespace

MotionSourceFile read_motion_source(const std::filesystem::path& path) {
  SourceReader r(path);
  const int64_t version = r.ints("source_version", 1)[0];
  if (version != kMotionSourceVersion) {
    throw Error(r.where("source_version") + " is " + std::to_string(version) + "; this toho reads version " +
                std::to_string(kMotionSourceVersion));
  }
  MotionSourceFile s;
  s.model_name = r.text("source_model");
  s.model_fingerprint = r.text("source_model_fingerprint");
  s.body_name = r.text("source_body");
  if (r.has("source_request")) s.request_json = r.text("source_request");
  if (r.has("source_refined")) s.refined = r.ints("source_refined", 1)[0] != 0;
  GenerateRequest& q = s.request;
  q.task = r.text("source_task");
  const std::vector<float> betas = r.floats("betas", std::vector<uint64_t>{kBodyShapes});
  std::copy(betas.begin(), betas.end(), q.betas.begin());
  q.start_pose = r.floats("source_start_pose", std::vector<uint64_t>{kBodyJoints, 6});
  const auto three = std::vector<uint64_t>{3};
  const std::vector<float> st = r.floats("source_start_translation", three);
  std::copy(st.begin(), st.end(), q.start_translation.begin());
  const std::vector<float> orot = r.floats("source_object_rotation", std::vector<uint64_t>{3, 3});
  std::copy(orot.begin(), orot.end(), q.object_rotation.begin());
  const std::vector<float> ot = r.floats("source_object_translation", three);
  std::copy(ot.begin(), ot.end(), q.object_translation.begin());
  const std::vector<double> durations = r.doubles("source_durations", 2);
  for (int k = 0; k < 2; ++k) {
    if (!(durations[k] > 0))
      throw Error(r.where("source_durations") + ": a segment lasts " + std::to_string(durations[k]) + " s, needs > 0");
  }
  q.approach.duration_seconds = durations[0];
  q.manipulation.duration_seconds = durations[1];
  MotionKeyframes keys;
  keys.sampler_output = r.floats("source_sampler_output", std::vector<uint64_t>{r.leading("source_sampler_output")});
  // (2, the goal net's outputs): the width is the model's, checked when the request runs.
  keys.goal_output = r.floats("source_goal_output", std::vector<uint64_t>{2, r.dimension("source_goal_output", 2, 1)});
  q.keyframes = std::move(keys);

  const double fps = r.doubles("mocap_frame_rate", 1)[0];
  if (!(fps > 0)) throw Error(r.where("mocap_frame_rate") + " is " + std::to_string(fps) + ", needs > 0");
  s.frame_rate = fps;
  const uint64_t frames = r.leading("tau");
  const std::vector<float> tau = r.floats("tau", std::vector<uint64_t>{frames});
  const std::vector<int64_t> segment = r.ints("segment", frames);
  for (uint64_t f = 0; f < frames; ++f) {
    if (segment[f] != 0 && segment[f] != 1) {
      throw Error(r.where("segment") + ": frame " + std::to_string(f) + " is in segment " + std::to_string(segment[f]) +
                  ", not 0 or 1");
    }
    if (!(tau[f] >= 0.0f && tau[f] <= 1.0f)) {
      throw Error(r.where("tau") + ": frame " + std::to_string(f) + " has τ " + std::to_string(tau[f]) +
                  ", outside [0, 1]");
    }
    s.tau[static_cast<size_t>(segment[f])].push_back(tau[f]);
  }
  if (s.tau[0].empty()) throw Error(r.where("segment") + ": the motion has no approach frame");
  if (s.tau[1].empty() || s.tau[1].front() != 0.0f) s.tau[1].insert(s.tau[1].begin(), 0.0f);
  s.frames = static_cast<uint32_t>(frames);
  return s;
}

std::vector<float> resampled_tau(std::span<const float> tau, double frame_rate, double duration_seconds, double fps) {
  if (!(fps > 0) || !std::isfinite(fps)) throw Error("resampled_tau: fps must be finite and > 0");
  const double ratio = fps / frame_rate;
  const double k = std::round(ratio);
  if (tau.size() >= 2 && k >= 1 && std::abs(ratio - k) < 1e-9) {
    const std::vector<float> grid = tau_uniform(static_cast<uint32_t>(tau.size()));
    if (std::equal(tau.begin(), tau.end(), grid.begin())) {
      const double frames = k * static_cast<double>(tau.size() - 1) + 1;
      if (frames > max_tau_frames) throw Error("resampled_tau: " + std::to_string(frames) + " frames, over the limit");
      return tau_uniform(static_cast<uint32_t>(frames));
    }
  }
  return tau_from_duration(duration_seconds, fps);
}

}  // namespace toho
