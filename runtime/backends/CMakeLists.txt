# The two implementations of toho::Backend: cpu (Eigen, OpenMP) and vulkan (the kernels).
toho_layer(toho_backends DEPENDS Vulkan::Vulkan toho_kernels Eigen3::Eigen OpenMP::OpenMP_CXX SOURCES
  cpu/cpu_backend.cpp
  cpu/host_buffer_pool.cpp
  vulkan/op_buffers.cpp
  vulkan/pipeline_catalog.cpp
  vulkan/vulkan_backend.cpp
)
# See runtime/ops/CMakeLists.txt: a GCC 12 false positive inside Eigen's AVX-512 GEMM.
set_source_files_properties(cpu/cpu_backend.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
