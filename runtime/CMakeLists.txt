# The runtime, one layer per folder, bottom up (cmake/Layers.cmake, docs/ARCHITECTURE.md).
add_subdirectory(math)
add_subdirectory(core)
add_subdirectory(ops)
add_subdirectory(body)
add_subdirectory(object)
add_subdirectory(export)
add_subdirectory(backends)
add_subdirectory(pipeline)
