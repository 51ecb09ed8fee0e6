# Compute shaders, one folder per op family; shared GLSL under common/ (and a family's own
# .glsl beside its kernels). Includes resolve against this folder: "common/rotation.glsl".
toho_embed_shaders(toho_kernels SOURCES
  linear/linear_register_tile.comp
  linear/linear_shared_tile.comp
  linear/fma_peak_probe.comp
  inr/fmm_synthesize.comp
  inr/inr_layer.comp
  inr/inr_output.comp
  body/rot6d_to_matrix.comp
  body/forward_kinematics.comp
  body/skin_vertices.comp
  object/object_motion.comp
  object/bps_encode.comp
  object/object_placement.comp
  refine/refine_pose.comp
  refine/attach_object.comp
  request/segment_keyframes.comp
  request/segment_to_canonical.comp
)
