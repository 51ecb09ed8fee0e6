# Tensor storage behind the public Tensor, and the library version.
toho_layer(toho_core DEPENDS Vulkan::Vulkan SOURCES
  tensor.cpp
  version.cpp
)
