#include "runtime/backends/vulkan/pipeline_catalog.hpp"

#include <algorithm>
#include <set>

#include "runtime/ops/body/body_plan.hpp"
#include "runtime/ops/inr/inr_plan.hpp"
#include "runtime/ops/object/object_plan.hpp"
#include "runtime/ops/refine/refine_plan.hpp"
#include "runtime/ops/request/request_plan.hpp"
#include "toho_kernels/shaders.hpp"

namespace toho::runtime {
namespace {

// The storage buffers each kernel binds: the operands VulkanBackend passes to OpBuffers, absent
// ones included (they bind a stand-in).
template <typename Push>
engine::KernelInterface interface_of(uint32_t storage_buffers) {
  return {storage_buffers, sizeof(Push)};
}

std::string constants_text(const std::vector<engine::SpecConstant>& constants) {
  std::string text;
  for (const auto& c : constants) {
    if (!text.empty()) text += " ";
    text += std::to_string(c.id) + "=" + std::to_string(c.value);
  }
  return text;
}

}  // namespace

std::vector<PipelineEntry> vulkan_backend_pipelines(const DeviceCaps& caps, const LinearTiling& tiling) {
  std::vector<PipelineEntry> entries;
  // Linear: both variants (VulkanBackendOptions picks either), vec4 loads or not.
  for (LinearVariant variant : {LinearVariant::register_tile, LinearVariant::shared_tile}) {
    for (bool vec4 : {false, true}) {
      LinearParams p;
      p.rows = 1, p.in_features = vec4 ? 4 : 3, p.out_features = 1;
      const LinearPlan plan = plan_linear(caps, variant, tiling, p);
      entries.push_back(
          {plan.shader, plan.interface, plan.constants,
           to_string(plan.variant) + (plan.vec4_k ? " vec4" : "") + " (" + constants_text(plan.constants) + ")"});
    }
  }
  // The INR layer: vec4 loads or not (the activation is a push constant).
  const InrLayerTiling inr = inr_layer_tiling(caps);
  for (bool vec4 : {false, true}) {
    auto constants = inr_layer_constants(inr, vec4);
    std::string variant = std::string(vec4 ? "vec4" : "scalar") + " (" + constants_text(constants) + ")";
    entries.push_back(
        {&kernels::inr_layer, interface_of<InrLayerPushConstants>(6), std::move(constants), std::move(variant)});
  }
  // The kernels without specialization constants.
  auto plain = [&](const kernels::ShaderCode& shader, engine::KernelInterface interface) {
    entries.push_back({&shader, interface, {}, ""});
  };
  plain(kernels::fmm_synthesize, interface_of<FmmPushConstants>(5));
  plain(kernels::inr_output, interface_of<InrOutputPushConstants>(8));
  plain(kernels::rot6d_to_matrix, interface_of<Rot6dPushConstants>(2));
  plain(kernels::forward_kinematics, interface_of<ForwardKinematicsPushConstants>(8));
  plain(kernels::skin_vertices, interface_of<SkinPushConstants>(7));
  plain(kernels::bps_encode, interface_of<BpsPushConstants>(4));
  plain(kernels::object_motion, interface_of<ObjectMotionPushConstants>(5));
  plain(kernels::object_placement, interface_of<ObjectPlacementPushConstants>(4));
  plain(kernels::segment_keyframes, interface_of<SegmentKeyframesPushConstants>(7));
  plain(kernels::segment_to_canonical, interface_of<SegmentToCanonicalPushConstants>(5));
  plain(kernels::refine_pose, interface_of<RefinePosePushConstants>(13));
  plain(kernels::attach_object, interface_of<AttachObjectPushConstants>(6));

  std::set<std::string> seen;
  std::vector<PipelineEntry> unique;
  for (auto& entry : entries) {
    if (seen.insert(entry.key()).second) unique.push_back(std::move(entry));
  }
  std::stable_sort(unique.begin(), unique.end(), [](const PipelineEntry& a, const PipelineEntry& b) {
    return std::string_view(a.shader->name) < std::string_view(b.shader->name);
  });
  return unique;
}

}  // namespace toho::runtime
