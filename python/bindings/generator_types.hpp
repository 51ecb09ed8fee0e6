#pragma once
// What toho.Generator, toho.Request and toho.Motion hold (bind_generator.cpp), shared with the
// exporters (bind_export.cpp): a Motion keeps its Generator's model and body, and the request
// as it ran, for its exports.
#include <array>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "python/bindings/backend_handle.hpp"
#include "python/bindings/handles.hpp"
#include "toho/generator.hpp"
#include "toho/ground_contact.hpp"
#include "toho/scene_support.hpp"

namespace toho::python {

struct GeneratorState {
  std::shared_ptr<BackendHandle> backend;
  std::shared_ptr<ModelHandle> model;
  std::shared_ptr<BodyModel> body;
  std::unique_ptr<Generator> generator;
  std::unique_ptr<GroundContact> ground;  // made on first use, under the backend's lock
  GenerateStats last_stats;
  ~GeneratorState() { generator.reset(); }  // before the backend it runs on
};

// A request as Python gives it: `toho.Request()` is `toho generate`'s default request (the
// model's first task, the mug on a table ahead, the body standing on the floor, 3.15 s per
// segment at 30 fps); what the model or body decides is resolved when it runs.
struct RequestSpec {
  std::string task;                     // empty: the model's first task
  std::shared_ptr<ObjectShape> object;  // null: none (only with keyframes)
  Matrix3 object_rotation{1, 0, 0, 0, 1, 0, 0, 0, 1};
  std::array<float, 3> object_translation{-0.15f, 0.92f, 1.60f};
  std::array<float, kBodyShapes> betas{};
  std::vector<float> start_pose;                          // 55 x 6
  std::optional<std::array<float, 3>> start_translation;  // none: on the floor
  uint64_t seed = 0;
  int64_t stream = -1;
  double fps = 30.0;  // the default schedules' and the exports' frame rate
  SegmentTiming approach, manipulation;
  std::optional<MotionKeyframes> keyframes;
  bool support = true;  // the exported scene's box under an object that starts above the floor
};

struct MotionResult {
  GeneratedMotion motion;
  GenerateRequest request;  // as it ran
  double fps = 30.0;
  std::optional<SupportBox> support;
  std::shared_ptr<GeneratorState> generator;
};

}  // namespace toho::python
