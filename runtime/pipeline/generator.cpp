// The four-stage runtime: host-side request checks and canonical frames, then per chunk every
// stage recorded on the backend with the glue ops of request_ops.hpp, and one read at the end.
#include "toho/generator.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>
#include <string>
#include <tuple>
#include <utility>

#include "runtime/math/motion_math.hpp"
#include "runtime/math/shortest_number.hpp"
#include "runtime/pipeline/canonical_frame.hpp"
#include "runtime/pipeline/refine_figures.hpp"
#include "runtime/pipeline/request_checks.hpp"
#include "runtime/pipeline/request_envelope.hpp"
#include "toho/body_rig.hpp"
#include "toho/decoder.hpp"
#include "toho/error.hpp"
#include "toho/inbetween.hpp"
#include "toho/philox.hpp"
#include "toho/tau_schedule.hpp"

namespace toho {
namespace {

using runtime::CanonicalFrame;
using runtime::Vec3;

// One valid request, made ready for the device.
struct Prepared {
  size_t index = 0;
  CanonicalFrame frame;
  Vec3 pelvis{};              // rest J_0 after the shape blend
  std::vector<float> start;   // 6 joints + 3, canonical
  Matrix3 object_rotation{};  // canonical
  Vec3 object_translation{};  // canonical
  uint32_t task = 0, goal_task = 0;
  std::vector<float> tau_approach, tau_manipulation;  // the manipulation's starts at 0
  bool manipulation_starts_at_zero = false;           // the caller's schedule did (else 0 was added)
  std::vector<float> z_object, z_touch, z_task;
  const MotionKeyframes* keyframes = nullptr;  // the request's own: stages 1 and 2 are skipped
  std::vector<std::string> warnings;           // the request runs; these go into its GeneratedMotion
};

Tensor upload(Backend& backend, std::span<const float> values) {
  Tensor t = backend.create_tensor(values.size());
  backend.write(t, values);
  return t;
}

// Seconds from the request's start of a frame at τ of its segment.
float frame_time(const GenerateRequest& q, bool manipulation, float tau) {
  return static_cast<float>(manipulation ? q.approach.duration_seconds + tau * q.manipulation.duration_seconds
                                         : tau * q.approach.duration_seconds);
}

// Stage 5's plan grid rows per segment (at least 2), 0 without it.
uint32_t plan_grid_rows(const GenerateOptions& options) {
  return options.refine ? std::max(2u, options.refine_settings.plan_grid) : 0;
}

// The chunk's object points, `points` per request (the most any has): shorter clouds repeat
// their first point, which leaves every nearest distance as it is.
std::vector<float> padded_object_points(std::span<const Prepared> chunk, std::span<const GenerateRequest> requests,
                                        uint32_t points) {
  std::vector<float> all_points;
  all_points.reserve(uint64_t{chunk.size()} * points * 3);
  for (const Prepared& p : chunk) {
    const auto& pts = requests[p.index].object->points;
    all_points.insert(all_points.end(), pts.begin(), pts.end());
    for (size_t k = pts.size() / 3; k < points; ++k) all_points.insert(all_points.end(), pts.begin(), pts.begin() + 3);
  }
  return all_points;
}

// A chunk's frame rows, laid out on the host: per request its approach then manipulation τ,
// then with stage 5 each request's plan grid rows. Stages 3, 4 and 5 record on these rows.
struct RowLayout {
  std::vector<FramePiece> segment_pieces;       // per segment: the rows its motion is evaluated at
  std::vector<FramePiece> request_pieces;       // per request: its frames, approach then manipulation
  std::vector<FramePiece> manipulation_pieces;  // per request: its manipulation frames
  std::vector<FramePiece> posed_pieces;         // what stage 4 poses: the frames, then the grid rows
  std::vector<RefinePiece> refine_pieces;       // with stage 5: per request its frames and grid rows
  std::vector<float> taus;                      // per row
  std::vector<float> times;                     // per row, seconds from the request's start; with stage 5 only
};

RowLayout lay_out_rows(std::span<const Prepared> chunk, std::span<const GenerateRequest> requests,
                       const GenerateOptions& options) {
  const auto n = static_cast<uint32_t>(chunk.size());
  std::vector<FramePiece> segment_pieces, request_pieces, manipulation_pieces;
  std::vector<float> taus, times;
  for (uint32_t r = 0; r < n; ++r) {
    const auto first = static_cast<uint32_t>(taus.size());
    const auto na = static_cast<uint32_t>(chunk[r].tau_approach.size());
    const auto nm = static_cast<uint32_t>(chunk[r].tau_manipulation.size());
    taus.insert(taus.end(), chunk[r].tau_approach.begin(), chunk[r].tau_approach.end());
    taus.insert(taus.end(), chunk[r].tau_manipulation.begin(), chunk[r].tau_manipulation.end());
    if (options.refine) {
      const GenerateRequest& q = requests[chunk[r].index];
      for (float t : chunk[r].tau_approach) times.push_back(frame_time(q, false, t));
      for (float t : chunk[r].tau_manipulation) times.push_back(frame_time(q, true, t));
    }
    segment_pieces.push_back({r, first, na});
    segment_pieces.push_back({n + r, first + na, nm});
    request_pieces.push_back({r, first, na + nm});
    manipulation_pieces.push_back({r, first + na, nm});
  }
  // Stage 5 plans on a fixed τ grid per segment, rows after the frames that are not output:
  // its corrections are then the same at the same τ whatever frames are asked for.
  std::vector<FramePiece> posed_pieces = request_pieces;
  std::vector<RefinePiece> refine_pieces;
  if (options.refine) {
    const uint32_t grid = plan_grid_rows(options);
    const std::vector<float> grid_tau = tau_uniform(grid);
    for (uint32_t r = 0; r < n; ++r) {
      const GenerateRequest& q = requests[chunk[r].index];
      const auto first = static_cast<uint32_t>(taus.size());
      for (int segment = 0; segment < 2; ++segment) {
        taus.insert(taus.end(), grid_tau.begin(), grid_tau.end());
        for (float t : grid_tau) times.push_back(frame_time(q, segment == 1, t));
        segment_pieces.push_back({segment == 0 ? r : n + r, first + segment * grid, grid});
      }
      posed_pieces.push_back({r, first, 2 * grid});
      const auto nm = static_cast<uint32_t>(chunk[r].tau_manipulation.size());
      refine_pieces.push_back({r, request_pieces[r].first_row, request_pieces[r].rows - nm, nm, first, grid});
    }
  }
  return {std::move(segment_pieces), std::move(request_pieces), std::move(manipulation_pieces),
          std::move(posed_pieces),   std::move(refine_pieces),  std::move(taus),
          std::move(times)};
}

// What stage 3 records for the stages after it. `scratch` and `motion` are its own inputs and
// intermediates: kept with the rest until record_chunk returns, so that no tensor is let go
// sooner than when record_chunk recorded every stage itself.
struct Stage3Motion {
  BodyShapes shapes;                         // the chunk's rest joints and markers
  uint32_t contact_count = 0;                // contact logits per row; 0: the model has no contact head
  Tensor rotations, translations, contacts;  // per row, canonical: joints x 9, 3, contact_count
  std::vector<Tensor> scratch;
  Motion motion;
};

// What stage 4 records: the body posed at every row, and the object's pose per row (written by
// stage 4 without stage 5, by stage 5 with it).
struct Stage4Posed {
  BodyFrames body;
  Tensor object_rotations, object_translations;  // per row, canonical: 9, 3
};

std::vector<float> read(Backend& backend, const Tensor& t) {
  std::vector<float> values(t.size());
  backend.read(t, values);
  return values;
}

}  // namespace

struct Generator::Impl {
  Impl(Backend& b, const Model& model, const BodyModel& body_model)
      : backend(b),
        manifest(model.manifest),
        body(body_model),
        sampler(b, model, "object_sampler"),
        goal(b, model, "goal_net"),
        inbetweener(b, model),
        rig(b, body_model) {
    // The stages are written for the SMPL-X tree and its first 10 shape directions.
    if (manifest.joints != kBodyJoints || manifest.betas != kBodyShapes) {
      throw Error("generator: the model's body has " + std::to_string(manifest.joints) + " joints and " +
                  std::to_string(manifest.betas) + " betas; the engine runs " + std::to_string(kBodyJoints) + " and " +
                  std::to_string(kBodyShapes));
    }
    const auto it = model.tensors.find("bps.basis");
    if (it == model.tensors.end()) throw Error("generator: the model has no tensor 'bps.basis'");
    basis = upload(b, it->second.values);
    if (goal.head("pose").offset != 0 || goal.head("transl").offset != manifest.pose_size()) {
      throw Error("generator: the goal net's heads must start with pose then transl");
    }
    if (sampler.head("t_off").offset != 0 || sampler.head("r_off").offset != 3) {
      throw Error("generator: the object sampler's heads must be t_off then r_off");
    }
  }

  std::string prepare(const GenerateRequest& q, size_t index, const GenerateOptions& options, Prepared& p) const;
  void place_in_canonical_frame(const GenerateRequest& q, std::span<const float> start_pose, Prepared& p) const;
  // A recorded chunk: what its read back needs.
  struct Pending {
    std::span<const Prepared> chunk;
    std::vector<FramePiece> request_pieces;
    std::vector<float> taus;
    uint32_t contact_count = 0;
    Tensor rotations, translations, joints, object_rotations, object_translations, sampler_out, goal_out, contacts;
    // With stage 5: the markers before and after it, its per-request summary, the object points it used.
    std::optional<RefineSettings> refine;
    Tensor raw_markers, markers, refine_summary, refine_plan;
    bool refine_points = false;
  };
  Pending record_chunk(std::span<const Prepared> chunk, std::span<const GenerateRequest> requests,
                       const GenerateOptions& options, GenerateStats* profile) const;
  Tensor record_stage1_object_sampler(std::span<const Prepared> chunk, std::span<const GenerateRequest> requests) const;
  Tensor record_stage2_goal_net(std::span<const Prepared> chunk, std::span<const GenerateRequest> requests,
                                const Tensor& sampler_out, const Tensor& initial) const;
  std::pair<Tensor, Tensor> upload_given_keyframes(std::span<const Prepared> chunk) const;
  Stage3Motion record_stage3_motion(std::span<const Prepared> chunk, std::span<const GenerateRequest> requests,
                                    const Tensor& goal_out, const RowLayout& layout) const;
  Stage4Posed record_stage4_body_and_object(const Stage3Motion& motion, const RowLayout& layout, uint32_t n,
                                            const Tensor& initial, bool refine) const;
  void record_stage5_refinement(Pending& pending, const BodyShapes& shapes, const BodyFrames& posed,
                                const Tensor& initial, std::span<const GenerateRequest> requests,
                                std::span<const float> times, std::span<const RefinePiece> pieces,
                                std::span<const FramePiece> manipulation_pieces, const RefineSettings& settings) const;
  void collect_chunk(const Pending& pending, std::span<const GenerateRequest> requests,
                     std::vector<GeneratedMotion>& out, GenerateStats* profile) const;

  Backend& backend;
  ModelManifest manifest;
  const BodyModel& body;
  CvaeDecoder sampler, goal;
  Inbetweener inbetweener;
  BodyRig rig;
  Tensor basis;
};

// A request's checks (runtime/pipeline/request_checks.cpp), then what the device needs of it: its
// τ schedules, its canonical frame with its start and object in it, the envelope's warnings and
// its latents. Returns the checks' error, or empty.
std::string Generator::Impl::prepare(const GenerateRequest& q, size_t index, const GenerateOptions& options,
                                     Prepared& p) const {
  const ModelManifest& m = manifest;
  runtime::CheckedRequest checked;
  std::string error = runtime::check_request(q, index, m, {sampler.output_size(), goal.output_size()}, checked);
  if (!error.empty()) return error;
  p.index = index;
  p.task = checked.task;
  p.goal_task =
      static_cast<uint32_t>(std::find(m.goal_tasks.begin(), m.goal_tasks.end(), q.task) - m.goal_tasks.begin());
  if (q.keyframes) p.keyframes = &*q.keyframes;
  p.tau_approach = std::move(checked.tau_approach);
  std::vector<float> manipulation = std::move(checked.tau_manipulation);
  p.manipulation_starts_at_zero = manipulation.front() == 0.0f;
  // Stage 4 needs the touch frame (τ = 0) as its reference.
  if (!p.manipulation_starts_at_zero) manipulation.insert(manipulation.begin(), 0.0f);
  p.tau_manipulation = std::move(manipulation);
  place_in_canonical_frame(q, checked.start_pose, p);

  // Outside what the model was trained on: a warning per figure, the request still runs.
  if (m.envelope && q.object) {
    const runtime::RequestFigures figures =
        runtime::request_figures(*q.object, p.object_rotation, p.object_translation);
    for (const auto& w : runtime::envelope_warnings(*m.envelope, figures, q.betas)) {
      p.warnings.push_back("request " + std::to_string(index) + ": " + w);
    }
  }

  if (p.keyframes != nullptr) return {};  // no latents: stages 1 and 2 do not run
  p.z_object.resize(m.object_latent);
  p.z_touch.resize(m.goal_latent);
  p.z_task.resize(m.goal_latent);
  const uint64_t stream = q.stream >= 0 ? static_cast<uint64_t>(q.stream) : index;
  standard_normals(q.seed, stream, LatentStage::object_sampler, options.temperature, p.z_object);
  standard_normals(q.seed, stream, LatentStage::goal_touch, options.temperature, p.z_touch);
  standard_normals(q.seed, stream, LatentStage::goal_task, options.temperature, p.z_task);
  return {};
}

// From the checked start pose (6D per joint, world): the shaped pelvis, the request's canonical
// frame and, in it, the start (its root turned, then t_c) and the object's initial pose.
void Generator::Impl::place_in_canonical_frame(const GenerateRequest& q, std::span<const float> start_pose,
                                               Prepared& p) const {
  // The shaped pelvis J_0 = joint_template[0] + joint_shapedirs[0] · β.
  for (int c = 0; c < 3; ++c) {
    double x = body.joint_template[c];
    for (uint32_t k = 0; k < kBodyShapes; ++k) x += double{body.joint_shapedirs[c * body.shape_count + k]} * q.betas[k];
    p.pelvis[c] = static_cast<float>(x);
  }
  const Matrix3 root = runtime::rotation_from_6d(start_pose.data());
  const Vec3 start_pelvis = {p.pelvis[0] + q.start_translation[0], p.pelvis[1] + q.start_translation[1],
                             p.pelvis[2] + q.start_translation[2]};
  p.frame = CanonicalFrame::of_start(root, start_pelvis);
  // Canonical start: the root turned by Y, t_c = Y (J_0 + t - o) - J_0.
  const Matrix3 root_c = p.frame.rotate(root, false);
  p.start.assign(start_pose.begin(), start_pose.end());
  std::copy_n(root_c.begin(), 6, p.start.begin());
  const Vec3 pelvis_rel = {start_pelvis[0] - p.frame.origin[0], start_pelvis[1], start_pelvis[2] - p.frame.origin[2]};
  const Vec3 t_c = p.frame.to_canonical(pelvis_rel);
  for (int c = 0; c < 3; ++c) p.start.push_back(t_c[c] - p.pelvis[c]);
  p.object_rotation = p.frame.rotate(q.object_rotation, false);
  p.object_translation = p.frame.to_canonical({q.object_translation[0] - p.frame.origin[0], q.object_translation[1],
                                               q.object_translation[2] - p.frame.origin[2]});
}

// Stage 1, the object sampler: reads each request's object latent, task, betas and the object's
// initial pose; writes its raw output row per request (t_off, r_off), canonical frame.
Tensor Generator::Impl::record_stage1_object_sampler(std::span<const Prepared> chunk,
                                                     std::span<const GenerateRequest> requests) const {
  const ModelManifest& m = manifest;
  const auto n = static_cast<uint32_t>(chunk.size());
  std::vector<float> z, onehot, betas, t_init, r_init;
  for (const Prepared& p : chunk) {
    const GenerateRequest& q = requests[p.index];
    z.insert(z.end(), p.z_object.begin(), p.z_object.end());
    for (uint32_t t = 0; t < m.tasks.size(); ++t) onehot.push_back(t == p.task ? 1.0f : 0.0f);
    betas.insert(betas.end(), q.betas.begin(), q.betas.end());
    t_init.insert(t_init.end(), p.object_translation.begin(), p.object_translation.end());
    r_init.insert(r_init.end(), p.object_rotation.begin(), p.object_rotation.begin() + 6);
  }
  const Tensor x_object = upload(backend, object_sampler_input(m, n, {z, onehot, betas, t_init, r_init}));
  return sampler.forward(x_object, n);
}

// Stage 2, the goal net: reads stage 1's rows, the objects' initial poses (`initial`) and points,
// each request's betas, task and goal latents; writes the goal net's rows [0, n) touch (object at
// its start), [n, 2n) task (at stage 1's target). t_o of the task rows and every BPS feature are
// written on the device.
Tensor Generator::Impl::record_stage2_goal_net(std::span<const Prepared> chunk,
                                               std::span<const GenerateRequest> requests, const Tensor& sampler_out,
                                               const Tensor& initial) const {
  const ModelManifest& m = manifest;
  const auto n = static_cast<uint32_t>(chunk.size());
  std::vector<float> goal_betas, goal_t, goal_onehot, goal_z;
  for (int block = 0; block < 2; ++block) {
    for (const Prepared& p : chunk) {
      const GenerateRequest& q = requests[p.index];
      goal_betas.insert(goal_betas.end(), q.betas.begin(), q.betas.end());
      if (block == 0) {
        goal_t.insert(goal_t.end(), p.object_translation.begin(), p.object_translation.end());
      } else {
        goal_t.insert(goal_t.end(), 3, 0.0f);
      }
      for (uint32_t t = 0; t < m.goal_tasks.size(); ++t)
        goal_onehot.push_back(t == (block == 0 ? 0u : p.goal_task) ? 1.0f : 0.0f);
      const auto& zz = block == 0 ? p.z_touch : p.z_task;
      goal_z.insert(goal_z.end(), zz.begin(), zz.end());
    }
  }
  const std::vector<float> no_bps(2ull * n * m.bps_points, 0.0f);
  Tensor goal_input = upload(backend, goal_net_input(m, 2 * n, {goal_betas, goal_t, no_bps, goal_onehot, goal_z}));
  std::vector<float> bps_rotations(2ull * n * 9, 0.0f);
  uint32_t points = 0;
  for (const Prepared& p : chunk) {
    std::copy(p.object_rotation.begin(), p.object_rotation.end(), bps_rotations.begin() + 9 * (&p - chunk.data()));
    points = std::max(points, static_cast<uint32_t>(requests[p.index].object->point_count()));
  }
  // Every row gets `points` points, the touch rows' then the task rows'.
  std::vector<float> all_points = padded_object_points(chunk, requests, points);
  const size_t block = all_points.size();
  all_points.resize(2 * block);
  std::copy_n(all_points.begin(), block, all_points.begin() + static_cast<std::ptrdiff_t>(block));
  Tensor bps_rot = upload(backend, bps_rotations);
  const uint32_t goal_stride = m.goal_net_input();
  backend.object_placement({n, sampler.output_size(), goal_stride, m.betas},
                           {&sampler_out, &initial, &goal_input, &bps_rot});
  const Tensor points_t = upload(backend, all_points);
  backend.bps_encode({2 * n, points, m.bps_points, goal_stride, m.betas + 3},
                     {&points_t, &bps_rot, &basis, &goal_input});
  return goal.forward(goal_input, 2 * n);
}

// Stages 1-5 of a chunk on the backend, nothing read back. A chunk is all fresh requests or all
// given keyframes (generate() groups them): the latter skip stages 1 and 2.
Generator::Impl::Pending Generator::Impl::record_chunk(std::span<const Prepared> chunk,
                                                       std::span<const GenerateRequest> requests,
                                                       const GenerateOptions& options, GenerateStats* profile) const {
  auto stage_start = std::chrono::steady_clock::now();
  // Profiling only: ends stage `stage` (1-5) with a finish() so that its work is counted in it.
  auto end_stage = [&](size_t stage) {
    if (profile == nullptr) return;
    backend.finish();
    const auto now = std::chrono::steady_clock::now();
    profile->stage_seconds[stage - 1] += std::chrono::duration<double>(now - stage_start).count();
    stage_start = now;
  };
  const auto n = static_cast<uint32_t>(chunk.size());
  // The objects' initial poses (rotation, translation; canonical), read by stages 2, 4 and 5.
  std::vector<float> initial;
  for (const Prepared& p : chunk) {
    initial.insert(initial.end(), p.object_rotation.begin(), p.object_rotation.end());
    initial.insert(initial.end(), p.object_translation.begin(), p.object_translation.end());
  }
  const Tensor initial_t = upload(backend, initial);
  Tensor sampler_out, goal_out;
  if (chunk.front().keyframes != nullptr) {
    std::tie(sampler_out, goal_out) = upload_given_keyframes(chunk);
  } else {
    sampler_out = record_stage1_object_sampler(chunk, requests);
    end_stage(1);
    goal_out = record_stage2_goal_net(chunk, requests, sampler_out, initial_t);
    end_stage(2);
  }
  RowLayout layout = lay_out_rows(chunk, requests, options);
  const Stage3Motion motion = record_stage3_motion(chunk, requests, goal_out, layout);
  end_stage(3);
  const Stage4Posed posed = record_stage4_body_and_object(motion, layout, n, initial_t, options.refine);
  end_stage(4);
  Pending pending{chunk,
                  std::move(layout.request_pieces),
                  std::move(layout.taus),
                  motion.contact_count,
                  motion.rotations,
                  motion.translations,
                  posed.body.joints,
                  posed.object_rotations,
                  posed.object_translations,
                  sampler_out,
                  goal_out,
                  motion.contacts};
  if (options.refine) {
    record_stage5_refinement(pending, motion.shapes, posed.body, initial_t, requests, layout.times,
                             layout.refine_pieces, layout.manipulation_pieces, options.refine_settings);
    end_stage(5);
  }
  return pending;
}

// Stages 1 and 2 skipped: the given keyframes uploaded as those stages would have written them,
// the sampler's row per request and the goal net's touch rows then task rows.
std::pair<Tensor, Tensor> Generator::Impl::upload_given_keyframes(std::span<const Prepared> chunk) const {
  const auto n = static_cast<uint32_t>(chunk.size());
  std::vector<float> sampled, goals(2ull * n * goal.output_size());
  for (uint32_t r = 0; r < n; ++r) {
    const MotionKeyframes& k = *chunk[r].keyframes;
    sampled.insert(sampled.end(), k.sampler_output.begin(), k.sampler_output.end());
    for (uint32_t block = 0; block < 2; ++block) {
      std::copy_n(k.goal_output.begin() + std::ptrdiff_t{block} * goal.output_size(), goal.output_size(),
                  goals.begin() + static_cast<std::ptrdiff_t>((uint64_t{block} * n + r) * goal.output_size()));
    }
  }
  Tensor sampler_out = upload(backend, sampled);
  Tensor goal_out = upload(backend, goals);
  return {sampler_out, goal_out};
}

// Stage 3, the inbetweener: reads stage 2's rows (`goal_out`), each request's betas and start,
// and the rows' τ; writes the body's shapes and, per row, the motion in the canonical frame
// (rotations, translations, contact logits). Keyframes in their segment frames, synthesis,
// evaluation, back to canonical.
Stage3Motion Generator::Impl::record_stage3_motion(std::span<const Prepared> chunk,
                                                   std::span<const GenerateRequest> requests, const Tensor& goal_out,
                                                   const RowLayout& layout) const {
  const ModelManifest& m = manifest;
  const auto n = static_cast<uint32_t>(chunk.size());
  const uint32_t joints = m.joints;
  std::vector<float> betas;
  for (const Prepared& p : chunk) {
    const GenerateRequest& q = requests[p.index];
    betas.insert(betas.end(), q.betas.begin(), q.betas.end());
  }
  const Tensor betas_t = upload(backend, betas);
  const BodyShapes shapes = rig.shape(betas_t, n, false);
  std::vector<float> start;
  for (const Prepared& p : chunk) start.insert(start.end(), p.start.begin(), p.start.end());
  const Tensor start_t = upload(backend, start);
  Tensor x_h = backend.create_tensor(2ull * n * m.inbetween_input());
  Tensor key_rotations = backend.create_tensor(2ull * n * 2 * joints * 9);
  Tensor key_translations = backend.create_tensor(2ull * n * 6);
  Tensor frames = backend.create_tensor(2ull * n * 4);
  backend.segment_keyframes({n, joints, goal.output_size()}, {&goal_out, &start_t, &shapes.rest_joints, &x_h,
                                                              &key_rotations, &key_translations, &frames});
  const Motion motion = inbetweener.synthesize_on_device(x_h, key_rotations, key_translations, 2 * n);
  const auto rows = static_cast<uint32_t>(layout.taus.size());
  const uint32_t contact_count = m.contact_head ? m.contact_markers : 0;
  const Tensor tau = upload(backend, layout.taus);
  Tensor rotations = backend.create_tensor(uint64_t{rows} * joints * 9);
  Tensor translations = backend.create_tensor(uint64_t{rows} * 3);
  Tensor contacts = contact_count > 0 ? backend.create_tensor(uint64_t{rows} * contact_count) : Tensor();
  motion.record(layout.segment_pieces, tau, rows, rotations, translations, contact_count > 0 ? &contacts : nullptr);
  backend.segment_to_canonical({layout.segment_pieces, rows, n, joints},
                               {&frames, &shapes.rest_joints, &rotations, &translations});
  return {shapes,       contact_count, rotations,
          translations, contacts,      {betas_t, start_t, x_h, key_rotations, key_translations, frames, tau},
          motion};
}

// Stage 4, the body and the object: reads stage 3's motion and shapes and the objects' initial
// poses; writes the body posed at every row (joints, skinning transforms, markers) and, without
// stage 5, the object carried by the hand through the manipulation.
Stage4Posed Generator::Impl::record_stage4_body_and_object(const Stage3Motion& motion, const RowLayout& layout,
                                                           uint32_t n, const Tensor& initial, bool refine) const {
  const auto rows = static_cast<uint32_t>(layout.taus.size());
  const BodyFrames posed =
      rig.pose(motion.shapes, layout.posed_pieces, rows, motion.rotations, motion.translations, {true, false});
  Tensor object_rotations = backend.create_tensor(uint64_t{rows} * 9);
  Tensor object_translations = backend.create_tensor(uint64_t{rows} * 3);
  if (!refine) {
    backend.object_motion({layout.manipulation_pieces, rows, n, rig.marker_count()},
                          {&posed.markers, &initial, &object_rotations, &object_translations});
  }
  return {posed, object_rotations, object_translations};
}

// Stage 5, the refinement: reads stage 4's posed body, stage 3's motion and contact logits, stage
// 1's rows, the objects' initial poses and points, and the rows' times; writes into the pending
// the pose refined in place (rotations, translations), the joints of the body posed again, the
// object rigid in the hand (object rotations, translations) and its refine fields.
void Generator::Impl::record_stage5_refinement(Pending& pending, const BodyShapes& shapes, const BodyFrames& posed,
                                               const Tensor& initial, std::span<const GenerateRequest> requests,
                                               std::span<const float> times, std::span<const RefinePiece> pieces,
                                               std::span<const FramePiece> manipulation_pieces,
                                               const RefineSettings& settings) const {
  const std::span<const Prepared> chunk = pending.chunk;
  const auto n = static_cast<uint32_t>(chunk.size());
  const auto rows = static_cast<uint32_t>(pending.taus.size());
  // The hand's reach uses the object's points when every request of the chunk has them.
  uint32_t points = 0;
  bool with_points = true;
  for (const Prepared& p : chunk) {
    const auto& q = requests[p.index];
    if (!q.object || q.object->points.empty()) with_points = false;
    if (with_points) points = std::max(points, static_cast<uint32_t>(q.object->point_count()));
  }
  const Tensor points_t = with_points ? upload(backend, padded_object_points(chunk, requests, points)) : Tensor();
  // Without a contact head every logit is 0: probability 0.5, below contact_on, nothing planted.
  const Tensor contacts = pending.contact_count == 8 ? pending.contacts : backend.create_tensor(uint64_t{rows} * 8);
  const Tensor time_t = upload(backend, times);
  Tensor plan = backend.create_tensor(uint64_t{rows} * kRefinePlan);
  Tensor summary = backend.create_tensor(uint64_t{n} * kRefineSummary);
  RefinePoseParams params{pieces, rows,    n, rig.marker_count(), with_points ? points : 0u, sampler.output_size(),
                          {},     settings};
  backend.refine_pose(
      params, {&posed.joints, &posed.transforms, &posed.markers, &contacts, &time_t, &initial, &pending.sampler_out,
               with_points ? &points_t : nullptr, &pending.rotations, &pending.translations, &plan, &summary});
  const BodyFrames refined =
      rig.pose(shapes, pending.request_pieces, rows, pending.rotations, pending.translations, {true, false});
  backend.attach_object(
      {manipulation_pieces, rows, n, params.rig.wrist},
      {&refined.joints, &refined.transforms, &initial, &pending.object_rotations, &pending.object_translations});
  pending.joints = refined.joints;
  pending.refine = settings;
  pending.raw_markers = posed.markers;
  pending.markers = refined.markers;
  pending.refine_summary = summary;
  pending.refine_plan = plan;
  pending.refine_points = with_points;
}

void Generator::Impl::collect_chunk(const Pending& pending, std::span<const GenerateRequest> requests,
                                    std::vector<GeneratedMotion>& out, GenerateStats* profile) const {
  const ModelManifest& m = manifest;
  const std::span<const Prepared> chunk = pending.chunk;
  const auto n = static_cast<uint32_t>(chunk.size());
  const uint32_t joints = m.joints, contact_count = pending.contact_count;
  const auto& request_pieces = pending.request_pieces;
  const auto& taus = pending.taus;
  const auto stage_start = std::chrono::steady_clock::now();
  // The chunk's read back (its one submit, or a wait for it when flushed), then the host's
  // part: world frame, 6D, axis-angle, time.
  const std::vector<float> rot = read(backend, pending.rotations), trans = read(backend, pending.translations),
                           joint_pos = read(backend, pending.joints), obj_rot = read(backend, pending.object_rotations),
                           obj_t = read(backend, pending.object_translations),
                           sampled = read(backend, pending.sampler_out), goals = read(backend, pending.goal_out),
                           logits = contact_count > 0 ? read(backend, pending.contacts) : std::vector<float>();
  const bool refined = pending.refine.has_value();
  const std::vector<float> raw_markers = refined ? read(backend, pending.raw_markers) : std::vector<float>(),
                           markers = refined ? read(backend, pending.markers) : std::vector<float>(),
                           refine_summary = refined ? read(backend, pending.refine_summary) : std::vector<float>(),
                           refine_plan = refined ? read(backend, pending.refine_plan) : std::vector<float>();
  const uint32_t marker_stride = rig.marker_count();
  // Each request fills its own GeneratedMotion: the host's part runs on every core.
#pragma omp parallel for schedule(dynamic)
  for (uint32_t r = 0; r < n; ++r) {
    const Prepared& p = chunk[r];
    const GenerateRequest& q = requests[p.index];
    GeneratedMotion& g = out[p.index];
    const CanonicalFrame& f = p.frame;
    const uint32_t na = request_pieces[r].rows - static_cast<uint32_t>(p.tau_manipulation.size());
    const bool shared_touch = p.tau_approach.back() == 1.0f && p.manipulation_starts_at_zero;
    const uint32_t skip = (!p.manipulation_starts_at_zero || shared_touch) ? 1u : 0u;  // manipulation rows not output
    for (uint32_t local = 0; local < request_pieces[r].rows; ++local) {
      const bool manipulation = local >= na;
      if (manipulation && local - na < skip) continue;
      const uint64_t row = uint64_t{request_pieces[r].first_row} + local;
      const float t = taus[row];
      g.tau.push_back(t);
      g.segment.push_back(manipulation ? 1 : 0);
      g.time.push_back(frame_time(q, manipulation, t));
      for (uint32_t j = 0; j < joints; ++j) {
        Matrix3 rj;
        std::copy_n(rot.begin() + static_cast<std::ptrdiff_t>((row * joints + j) * 9), 9, rj.begin());
        if (j == 0) rj = f.rotate(rj, true);
        g.rotations.insert(g.rotations.end(), rj.begin(), rj.end());
        g.pose_6d.insert(g.pose_6d.end(), rj.begin(), rj.begin() + 6);
        const AxisAngle aa = axis_angle_from_rotation(rj);
        g.axis_angle.insert(g.axis_angle.end(), aa.begin(), aa.end());
        const Vec3 jw = f.to_world({joint_pos[(row * joints + j) * 3], joint_pos[(row * joints + j) * 3 + 1],
                                    joint_pos[(row * joints + j) * 3 + 2]});
        g.joints.insert(g.joints.end(), {jw[0] + f.origin[0], jw[1], jw[2] + f.origin[2]});
      }
      // t_w = Y^T (t_c + J_0) + o - J_0.
      const Vec3 tw = f.to_world(
          {trans[row * 3] + p.pelvis[0], trans[row * 3 + 1] + p.pelvis[1], trans[row * 3 + 2] + p.pelvis[2]});
      g.translation.insert(g.translation.end(),
                           {tw[0] + f.origin[0] - p.pelvis[0], tw[1] - p.pelvis[1], tw[2] + f.origin[2] - p.pelvis[2]});
      if (manipulation) {
        Matrix3 orc;
        std::copy_n(obj_rot.begin() + static_cast<std::ptrdiff_t>(row * 9), 9, orc.begin());
        const Matrix3 ow = f.rotate(orc, true);
        g.object_rotation.insert(g.object_rotation.end(), ow.begin(), ow.end());
        const Vec3 otw = f.to_world({obj_t[row * 3], obj_t[row * 3 + 1], obj_t[row * 3 + 2]});
        g.object_translation.insert(g.object_translation.end(), {otw[0] + f.origin[0], otw[1], otw[2] + f.origin[2]});
      } else {
        g.object_rotation.insert(g.object_rotation.end(), q.object_rotation.begin(), q.object_rotation.end());
        g.object_translation.insert(g.object_translation.end(), q.object_translation.begin(),
                                    q.object_translation.end());
      }
      for (uint32_t c = 0; c < contact_count; ++c) {
        g.contacts.push_back(1.0f / (1.0f + std::exp(-logits[row * contact_count + c])));
      }
    }
    g.frames = static_cast<uint32_t>(g.tau.size());
    if (q.object) {
      for (const auto& w : q.object->warnings) g.warnings.push_back("request " + std::to_string(p.index) + ": " + w);
    }
    g.warnings.insert(g.warnings.end(), p.warnings.begin(), p.warnings.end());
    const float* s = &sampled[uint64_t{r} * sampler.output_size()];
    g.keyframes.sampler_output.assign(s, s + sampler.output_size());
    for (uint64_t block = 0; block < 2; ++block) {
      const auto row = goals.begin() + static_cast<std::ptrdiff_t>((block * n + r) * goal.output_size());
      g.keyframes.goal_output.insert(g.keyframes.goal_output.end(), row, row + goal.output_size());
    }
    const Matrix3 off = runtime::rotation_from_6d(s + 3);
    const Matrix3 target_rotation = runtime::multiply(off, p.object_rotation);  // stage 1's, canonical
    if (refined) {
      const uint64_t first = request_pieces[r].first_row, last = first + request_pieces[r].rows - 1;
      float initial[12], final_pose[12], target[12];
      std::copy(p.object_rotation.begin(), p.object_rotation.end(), initial);
      std::copy(p.object_translation.begin(), p.object_translation.end(), initial + 9);
      std::copy_n(obj_rot.begin() + static_cast<std::ptrdiff_t>(last * 9), 9, final_pose);
      std::copy_n(obj_t.begin() + static_cast<std::ptrdiff_t>(last * 3), 3, final_pose + 9);
      std::copy(target_rotation.begin(), target_rotation.end(), target);
      for (int c = 0; c < 3; ++c) target[9 + c] = p.object_translation[c] + s[c];
      runtime::RefineMeasureInput in;
      in.markers_before = raw_markers.data() + first * marker_stride * 3;
      in.markers_after = markers.data() + first * marker_stride * 3;
      in.marker_stride = marker_stride;
      in.rows = request_pieces[r].rows;
      in.touch_row = na;
      in.plan = refine_plan.data() + first * kRefinePlan;
      in.summary = refine_summary.data() + uint64_t{r} * kRefineSummary;
      if (pending.refine_points) in.object_points = q.object->points;
      in.object_initial = initial;
      in.object_final = final_pose;
      in.object_target = target;
      in.settings = *pending.refine;
      g.refinement = runtime::measure_refinement(in);
    }
    g.final_object_rotation = f.rotate(target_rotation, true);
    const Vec3 ft =
        f.to_world({p.object_translation[0] + s[0], p.object_translation[1] + s[1], p.object_translation[2] + s[2]});
    g.final_object_translation = {ft[0] + f.origin[0], ft[1], ft[2] + f.origin[2]};
  }
  if (profile != nullptr) {
    profile->output_seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - stage_start).count();
  }
}

Generator::Generator(Backend& backend, const Model& model, const BodyModel& body)
    : impl_(std::make_unique<Impl>(backend, model, body)) {}

Generator::~Generator() = default;

uint32_t Generator::chunk_capacity(uint64_t frames_per_request) const {
  const Impl& g = *impl_;
  // Two inbetweener sequences per request in one group; the frame tensors within one op.
  const uint64_t by_group = g.inbetweener.group_capacity() / 2;
  const uint64_t row_bytes = 4ull * std::max<uint32_t>(g.manifest.joints * 12, g.manifest.inr_width + 16);
  const uint64_t limit = std::min<uint64_t>(g.backend.max_op_tensor_bytes(), 256ull << 20);
  const uint64_t by_frames = std::max<uint64_t>(1, limit / (row_bytes * std::max<uint64_t>(frames_per_request, 1)));
  return static_cast<uint32_t>(std::clamp<uint64_t>(std::min(by_group, by_frames), 1, 4096));
}

std::vector<GeneratedMotion> Generator::generate(std::span<const GenerateRequest> requests,
                                                 const GenerateOptions& options, GenerateStats* stats) const {
  const auto start_time = std::chrono::steady_clock::now();
  if (stats != nullptr) *stats = {};
  // Scales every latent of every request: out of range, nothing runs.
  if (!(options.temperature >= 0 && options.temperature <= kMaxTemperature)) {
    throw Error("generate: temperature " + runtime::shortest_text(options.temperature) + " is outside [0, " +
                runtime::shortest_text(kMaxTemperature) + "]");
  }
  std::vector<GeneratedMotion> out(requests.size());
  std::vector<Prepared> ready;
  uint64_t most_frames = 1;
  for (size_t i = 0; i < requests.size(); ++i) {
    Prepared p;
    std::string error = impl_->prepare(requests[i], i, options, p);
    if (!error.empty()) {
      out[i].error = std::move(error);
      continue;
    }
    most_frames = std::max<uint64_t>(
        most_frames, p.tau_approach.size() + p.tau_manipulation.size() + 2ull * plan_grid_rows(options));
    ready.push_back(std::move(p));
  }
  uint32_t per_chunk = chunk_capacity(most_frames);
  if (options.max_chunk_requests > 0) per_chunk = std::min(per_chunk, options.max_chunk_requests);
  if (options.on_motion) {
    per_chunk = std::min(per_chunk, static_cast<uint32_t>(std::max<uint64_t>(1, kStreamChunkFrames / most_frames)));
  }
  uint32_t chunks = 0;
  uint64_t frames_done = 0;
  GenerateStats* profile = options.profile_stages && stats != nullptr ? stats : nullptr;
  // Double-buffered: chunk k is recorded and started, then chunk k - 1 is read back and
  // assembled on the host while the device runs chunk k.
  std::optional<Impl::Pending> pending;
  size_t collected = 0;
  if (options.on_motion) {
    for (size_t i = 0; i < requests.size(); ++i) {
      if (!out[i].error.empty()) options.on_motion(i, std::move(out[i]));
    }
  }
  auto collect = [&](const Impl::Pending& p) {
    impl_->collect_chunk(p, requests, out, profile);
    for (const Prepared& r : p.chunk) frames_done += out[r.index].frames;
    collected += p.chunk.size();
    if (options.on_chunk_done) options.on_chunk_done(collected, ready.size(), frames_done);
    if (options.on_motion) {
      for (const Prepared& r : p.chunk) {
        options.on_motion(r.index, std::move(out[r.index]));
        out[r.index] = GeneratedMotion();
      }
    }
  };
  // Requests with keyframes skip stages 1 and 2: they form chunks of their own, after the others.
  const auto keyed =
      std::stable_partition(ready.begin(), ready.end(), [](const Prepared& p) { return p.keyframes == nullptr; });
  const size_t fresh = static_cast<size_t>(keyed - ready.begin());
  for (const auto& [begin, end] : {std::pair<size_t, size_t>{0, fresh}, {fresh, ready.size()}}) {
    for (size_t first = begin; first < end; first += per_chunk) {
      const size_t count = std::min<size_t>(per_chunk, end - first);
      Impl::Pending next = impl_->record_chunk(std::span(ready).subspan(first, count), requests, options, profile);
      impl_->backend.flush();
      ++chunks;
      if (pending) collect(*pending);
      pending = std::move(next);
    }
  }
  if (pending) collect(*pending);
  if (stats != nullptr) {
    stats->chunks = chunks;
    stats->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  }
  return out;
}

}  // namespace toho
