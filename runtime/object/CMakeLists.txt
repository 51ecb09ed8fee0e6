# Objects (docs/OBJECTS.md): OBJ/PLY import (assimp), surface sampling, built-in objects, checks.
toho_layer(toho_object DEPENDS PkgConfig::ASSIMP SOURCES
  ply_layout_check.cpp
  obj_layout_check.cpp
  mesh_import.cpp
  surface_sampling.cpp
  object_checks.cpp
  object_shape.cpp
  builtin_objects.cpp
  posed_bounds.cpp
)
