# `import toho` (docs/PYTHON.md): a pybind11 extension over the public API only (include/toho;
# its row in cmake/Layers.cmake), written to build/python so that PYTHONPATH=build/python
# imports this build, and installed into TOHO_PYTHON_INSTALL_DIR by `cmake --install`.
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  # Debian's interpreter, whose numpy and torch the tests use (not a pyenv shim on PATH).
  set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python the module is built for")
endif()
find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
find_package(pybind11 2.10 CONFIG REQUIRED)

# NO_EXTRAS: no LTO and no strip, as the rest of the build.
pybind11_add_module(toho_python MODULE NO_EXTRAS
  module.cpp arrays.cpp backend_handle.cpp
  bind_context.cpp bind_model.cpp bind_body.cpp bind_object.cpp bind_rotation.cpp bind_tau.cpp
  bind_generator.cpp bind_inbetween.cpp bind_export.cpp)
set_target_properties(toho_python PROPERTIES OUTPUT_NAME toho LIBRARY_OUTPUT_DIRECTORY "${PROJECT_BINARY_DIR}/python")
target_include_directories(toho_python PRIVATE "${PROJECT_SOURCE_DIR}")
target_link_libraries(toho_python PRIVATE toho)
target_compile_options(toho_python PRIVATE ${TOHO_WARNINGS})
target_compile_definitions(toho_python PRIVATE TOHO_VERSION="${PROJECT_VERSION}")
add_dependencies(toho_python toho_layering)

if(TOHO_INSTALL)
  # Relative to CMAKE_INSTALL_PREFIX: Debian's interpreter looks in PREFIX/lib/python3.X/dist-packages
  # for /usr/local, others in site-packages.
  execute_process(COMMAND "${Python_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_default_scheme())"
    OUTPUT_VARIABLE toho_python_scheme OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(toho_python_packages site-packages)
  if(toho_python_scheme STREQUAL "posix_local")
    set(toho_python_packages dist-packages)
  endif()
  set(TOHO_PYTHON_INSTALL_DIR "lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/${toho_python_packages}"
    CACHE PATH "Where `cmake --install` puts the toho Python module (relative: under the prefix)")
  install(TARGETS toho_python LIBRARY DESTINATION "${TOHO_PYTHON_INSTALL_DIR}")
endif()
