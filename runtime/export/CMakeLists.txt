# Motion exports (docs/EXPORTS.md): glTF binary, AMASS-style and AMASS-exact .npz, JSON.
toho_layer(toho_exports DEPENDS nlohmann_json::nlohmann_json Eigen3::Eigen SOURCES
  export_input.cpp
  glb_writer.cpp
  gltf_motion.cpp
  amass_npz.cpp
  amass_exact_npz.cpp
  motion_source.cpp
  motion_json.cpp
  refinement_json.cpp
  scene_support.cpp
)
