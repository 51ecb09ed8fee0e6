# Host-side math shared by the cpu twins, the stages and the exports (rotations, Kabsch, Philox).
toho_layer(toho_math DEPENDS Eigen3::Eigen SOURCES
  rotation.cpp
  philox.cpp
)
