# Bodies (docs/BODY.md): skeleton, SMPL-X loader, markers, the rig, pose presets, and the
# procedural default body (procedural/), built in code with no data file.
toho_layer(toho_body DEPENDS nlohmann_json::nlohmann_json SOURCES
  skeleton.cpp
  body_model.cpp
  marker_table.cpp
  smplx_loader.cpp
  body_rig.cpp
  ground_contact.cpp
  pose_presets.cpp
  procedural/polygon_mesh.cpp
  procedural/catmull_clark.cpp
  procedural/cage_tube.cpp
  procedural/body_skeleton.cpp
  procedural/body_cage.cpp
  procedural/body_markers.cpp
  procedural/procedural_body.cpp
)
