toho_embed_shaders(toho_kernels SOURCES
  linear_register_tile.comp
  linear_shared_tile.comp
  fma_peak_probe.comp
  fmm_synthesize.comp
  inr_layer.comp
  inr_output.comp
  rot6d_to_matrix.comp
  forward_kinematics.comp
  skin_vertices.comp
  object_motion.comp
  refine_pose.comp
  attach_object.comp
  bps_encode.comp
  object_placement.comp
  segment_keyframes.comp
  segment_to_canonical.comp
)
