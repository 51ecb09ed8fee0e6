# One folder, one layer: each folder of the library is an OBJECT library whose objects go into
# `toho`. A layer names the third-party packages it compiles against; which of our own folders it
# may include is the table in cmake/Layers.cmake, checked on every build (toho_layering).
#
#   toho_layer(NAME SOURCES file... [DEPENDS target...])
function(toho_layer name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPENDS" ${ARGN})
  add_library(${name} OBJECT ${ARG_SOURCES})
  target_include_directories(${name} PRIVATE "${PROJECT_SOURCE_DIR}/include" "${PROJECT_SOURCE_DIR}")
  target_link_libraries(${name} PRIVATE ${ARG_DEPENDS})
  target_compile_options(${name} PRIVATE ${TOHO_WARNINGS} ${TOHO_ARCH_FLAGS})
  target_compile_definitions(${name} PRIVATE TOHO_VERSION="${PROJECT_VERSION}")
  add_dependencies(${name} toho_layering)
  target_sources(toho PRIVATE $<TARGET_OBJECTS:${name}>)
endfunction()
