cmake_minimum_required(VERSION 3.25)
project(toho_vk VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Off by default: the binaries run on any x86-64 node of a cluster, and every node then gives
# the same bytes (docs/BATCH.md, "Portable binaries"). ON is up to 1.5x faster on the cpu
# backend's INR here, for a machine that runs its own build.
option(TOHO_NATIVE "Compile for this machine's instruction set (-march=native)" OFF)
# Inside another project (add_subdirectory) only the library and the CLI are built by default.
option(TOHO_BUILD_TESTS "Build the GoogleTest suite" ${PROJECT_IS_TOP_LEVEL})
option(TOHO_BUILD_BENCH "Build the benchmarks" ${PROJECT_IS_TOP_LEVEL})
option(TOHO_INSTALL "Install the library, headers, CLI and CMake package" ${PROJECT_IS_TOP_LEVEL})
# `import toho` (python/bindings, docs/PYTHON.md): pybind11 and the Python headers from
# scripts/install-deps.sh. An extension module is a shared object, so the static library is
# then compiled position-independent (-fPIC; Debian's default -fPIE is not enough).
option(TOHO_BUILD_PYTHON "Build the Python module (pybind11)" ${PROJECT_IS_TOP_LEVEL})
if(TOHO_BUILD_PYTHON)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

find_package(Vulkan REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(glm REQUIRED)  # host-side small-vector math mirroring GLSL (runtime/ops/refine/refine_math.hpp)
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

include(GNUInstallDirs)
include(cmake/EmbedShaders.cmake)
include(cmake/EmbedFile.cmake)
# The default model `toho generate` runs (include/toho/default_model.hpp): compiled into the
# library, re-embedded when the file changes.
set(TOHO_DEFAULT_MODEL "${CMAKE_CURRENT_SOURCE_DIR}/models/toho-demo-procedural.safetensors" CACHE FILEPATH
  "The toho-weights file embedded as the default model")
include(cmake/TohoLayer.cmake)
add_subdirectory(kernels)

# The library: one OBJECT library per folder (cmake/TohoLayer.cmake), all objects in `toho`.
add_library(toho)
add_library(toho::toho ALIAS toho)
target_compile_features(toho PUBLIC cxx_std_20)
target_include_directories(toho PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Only what a program linking the static library needs; header-only packages (Eigen, GLM,
# nlohmann-json) are compile-time dependencies of the layers that use them.
target_link_libraries(toho
  PUBLIC Vulkan::Vulkan
  PRIVATE OpenMP::OpenMP_CXX PkgConfig::LIBZIP PkgConfig::ASSIMP)
target_sources(toho PRIVATE $<TARGET_OBJECTS:toho_kernels>)
toho_embed_file(toho toho_default_model "${TOHO_DEFAULT_MODEL}")
# The layering table (cmake/Layers.cmake), checked before any layer compiles.
add_custom_target(toho_layering
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/CheckLayering.cmake
  COMMENT "Checking the include layering (cmake/Layers.cmake)"
  VERBATIM)
add_subdirectory(engine)
add_subdirectory(weights_format)
add_subdirectory(runtime)

add_executable(toho_cli cli/main.cpp cli/devices_command.cpp cli/selftest_command.cpp cli/weights_commands.cpp
  cli/device_json.cpp cli/body_command.cpp cli/object_command.cpp cli/generate_command.cpp
  cli/request_spec.cpp cli/request_fields.cpp cli/request_set.cpp cli/start_pose.cpp cli/start_pose_file.cpp
  cli/write_pool.cpp cli/option_reader.cpp cli/upsample_command.cpp cli/backend_choice.cpp
  cli/run_manifest.cpp cli/out_folder_lock.cpp)
set_target_properties(toho_cli PROPERTIES OUTPUT_NAME toho)
target_include_directories(toho_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(toho_cli PRIVATE toho nlohmann_json::nlohmann_json OpenSSL::Crypto)
target_compile_options(toho_cli PRIVATE ${TOHO_WARNINGS})
target_compile_definitions(toho_cli PRIVATE TOHO_VERSION="${PROJECT_VERSION}")

# `cmake --install`: headers, the static library, the CLI, and a CMake package, so another
# project can `find_package(toho CONFIG REQUIRED)` and link `toho::toho` (docs/EMBEDDING.md).
if(TOHO_INSTALL)
  include(CMakePackageConfigHelpers)
  install(TARGETS toho EXPORT tohoTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
  install(TARGETS toho_cli RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  install(DIRECTORY include/toho DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
  set(toho_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/toho)
  install(EXPORT tohoTargets NAMESPACE toho:: DESTINATION ${toho_cmake_dir})
  configure_package_config_file(cmake/tohoConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/tohoConfig.cmake
    INSTALL_DESTINATION ${toho_cmake_dir})
  write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/tohoConfigVersion.cmake
    COMPATIBILITY SameMinorVersion)
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/tohoConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/tohoConfigVersion.cmake
    DESTINATION ${toho_cmake_dir})
endif()

if(TOHO_BUILD_PYTHON)
  add_subdirectory(python/bindings)
endif()
if(TOHO_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(TOHO_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
