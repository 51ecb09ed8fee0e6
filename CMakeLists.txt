cmake_minimum_required(VERSION 3.25)
project(toho_vk VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Off by default: the binaries run on any x86-64 node of a cluster, and every node then gives
# the same bytes (docs/BATCH.md, "Portable binaries"). ON is up to 1.5x faster on the cpu
# backend's INR here, for a machine that runs its own build.
option(TOHO_NATIVE "Compile for this machine's instruction set (-march=native)" OFF)
option(TOHO_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TOHO_BUILD_BENCH "Build the benchmarks" ON)

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(glm REQUIRED)  # host-side small-vector math mirroring GLSL (runtime/refine_math.hpp)
find_package(OpenMP REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)  # SHA-256 of the outputs in manifest.jsonl
find_program(GLSLANG_VALIDATOR glslangValidator REQUIRED)
# .npz archives (SMPL-X body files, motion exports): zip and deflate come from libzip.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
# Object meshes and point clouds (.obj, .ply): parsed by assimp (runtime/object/mesh_import.cpp).
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)

# Warnings as errors on our own code; third-party headers are included as SYSTEM.
# -Wno-missing-field-initializers: `VkFoo info{VK_STRUCTURE_TYPE_FOO}` (zero the rest) is the Vulkan idiom.
set(TOHO_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wno-missing-field-initializers -Werror)
# GCC 12 at -O3 reports -Wrestrict inside libstdc++ for plain std::string concatenation (GCC bug
# 105329, a false positive); it is off for that reason alone.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  list(APPEND TOHO_WARNINGS -Wno-restrict)
endif()
set(TOHO_ARCH_FLAGS "")
if(TOHO_NATIVE)
  set(TOHO_ARCH_FLAGS -march=native)
endif()

# No FMA contraction of scalar code: results then do not depend on -march or on which target a
# header is compiled into (tests compare the engine's outputs bit for bit). Eigen's kernels use
# FMA intrinsics explicitly and are unaffected.
add_compile_options(-ffp-contract=off)

include(cmake/EmbedShaders.cmake)
include(cmake/EmbedFile.cmake)
# The default model `toho generate` runs (include/toho/default_model.hpp): compiled into the
# library, re-embedded when the file changes.
set(TOHO_DEFAULT_MODEL "${CMAKE_CURRENT_SOURCE_DIR}/models/toho-demo-procedural.safetensors" CACHE FILEPATH
  "The toho-weights file embedded as the default model")
# The procedural body's sources: their own list, kept next to them.
include(runtime/body/procedural/sources.cmake)
add_subdirectory(kernels)

add_library(toho
  engine/vk_result.cpp
  engine/device_caps.cpp
  engine/instance.cpp
  engine/device_selection.cpp
  engine/context.cpp
  engine/range_allocator.cpp
  engine/buffer_arena.cpp
  engine/pipeline_cache.cpp
  engine/hazard_tracker.cpp
  engine/command_stream.cpp
  runtime/tensor.cpp
  runtime/linear_validation.cpp
  runtime/linear_plan.cpp
  runtime/linear_check.cpp
  runtime/cpu_backend.cpp
  runtime/cpu_inr_ops.cpp
  runtime/cpu_body_ops.cpp
  runtime/body_validation.cpp
  runtime/cpu_object_ops.cpp
  runtime/object_validation.cpp
  runtime/cpu_refine_ops.cpp
  runtime/refine_validation.cpp
  runtime/refine_figures.cpp
  runtime/cpu_request_ops.cpp
  runtime/request_validation.cpp
  runtime/host_buffer_pool.cpp
  runtime/inr_validation.cpp
  runtime/inr_plan.cpp
  runtime/vulkan_backend.cpp
  runtime/self_test.cpp
  runtime/tau_schedule.cpp
  runtime/inbetweener.cpp
  runtime/generator.cpp
  runtime/request_envelope.cpp
  runtime/cvae_decoder.cpp
  runtime/version.cpp
  weights_format/dtype.cpp
  weights_format/mapped_file.cpp
  weights_format/safetensors_reader.cpp
  weights_format/safetensors_writer.cpp
  weights_format/manifest.cpp
  weights_format/schema.cpp
  weights_format/model_file.cpp
  weights_format/init_weights.cpp
  weights_format/model_fingerprint.cpp
  weights_format/bounded_json.cpp
  weights_format/default_model.cpp
  weights_format/npy.cpp
  weights_format/npz_reader.cpp
  weights_format/npz_writer.cpp
  runtime/body/skeleton.cpp
  runtime/body/body_model.cpp
  runtime/body/marker_table.cpp
  runtime/body/smplx_loader.cpp
  runtime/body/body_rig.cpp
  runtime/body/pose_presets.cpp
  runtime/rotation.cpp
  runtime/philox.cpp
  ${TOHO_PROCEDURAL_BODY_SOURCES}
  # Objects (docs/OBJECTS.md): OBJ/PLY import, surface sampling, built-in objects, checks.
  runtime/object/ply_layout_check.cpp
  runtime/object/mesh_import.cpp
  runtime/object/surface_sampling.cpp
  runtime/object/object_checks.cpp
  runtime/object/object_shape.cpp
  runtime/object/builtin_objects.cpp
  runtime/object/posed_bounds.cpp
  # Motion exports (docs/EXPORTS.md): glTF binary, AMASS-style .npz, JSON.
  runtime/export/export_input.cpp
  runtime/export/glb_writer.cpp
  runtime/export/gltf_motion.cpp
  runtime/export/amass_npz.cpp
  runtime/export/motion_source.cpp
  runtime/export/motion_json.cpp
  runtime/export/refinement_json.cpp
  runtime/export/scene_support.cpp
)
add_library(toho::toho ALIAS toho)
toho_embed_file(toho toho_default_model "${TOHO_DEFAULT_MODEL}")
target_include_directories(toho
  PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(toho
  PUBLIC Vulkan::Vulkan
  PRIVATE toho_kernels Eigen3::Eigen glm::glm OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json PkgConfig::LIBZIP PkgConfig::ASSIMP)
target_compile_options(toho PRIVATE ${TOHO_WARNINGS} ${TOHO_ARCH_FLAGS})
target_compile_definitions(toho PRIVATE TOHO_VERSION="${PROJECT_VERSION}")
# GCC 12 reports `__Y may be used uninitialized` inside its own avx512fintrin.h when Eigen's
# GEMM kernels are inlined (a known false positive of _mm512_undefined_ps); only there.
set_source_files_properties(runtime/cpu_backend.cpp runtime/cpu_inr_ops.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)

add_executable(toho_cli cli/main.cpp cli/devices_command.cpp cli/selftest_command.cpp cli/weights_commands.cpp
  cli/device_json.cpp cli/body_command.cpp cli/object_command.cpp cli/generate_command.cpp
  cli/generate_request.cpp cli/option_reader.cpp cli/upsample_command.cpp cli/backend_choice.cpp
  cli/run_manifest.cpp)
set_target_properties(toho_cli PROPERTIES OUTPUT_NAME toho)
target_include_directories(toho_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(toho_cli PRIVATE toho nlohmann_json::nlohmann_json OpenSSL::Crypto)
target_compile_options(toho_cli PRIVATE ${TOHO_WARNINGS})
target_compile_definitions(toho_cli PRIVATE TOHO_VERSION="${PROJECT_VERSION}")

if(TOHO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TOHO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
