# Every op family's validation, Vulkan plan and cpu twin, one folder per family.
toho_layer(toho_ops DEPENDS Vulkan::Vulkan toho_kernels Eigen3::Eigen glm::glm OpenMP::OpenMP_CXX SOURCES
  op_checks.cpp
  linear/linear_validation.cpp
  linear/linear_plan.cpp
  linear/linear_check.cpp
  inr/inr_validation.cpp
  inr/inr_plan.cpp
  inr/cpu_inr_ops.cpp
  body/body_validation.cpp
  body/cpu_body_ops.cpp
  object/object_validation.cpp
  object/cpu_object_ops.cpp
  refine/refine_validation.cpp
  refine/cpu_refine_ops.cpp
  request/request_validation.cpp
  request/cpu_request_ops.cpp
)
# GCC 12 reports `__Y may be used uninitialized` inside its own avx512fintrin.h when Eigen's
# GEMM kernels are inlined (a known false positive of _mm512_undefined_ps); only there.
set_source_files_properties(inr/cpu_inr_ops.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
