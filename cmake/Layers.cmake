# The library's layers, bottom up, and the folders each may include (its own always). A quoted
# #include "folder/..." outside its row is a build error (cmake/CheckLayering.cmake); the picture
# is in docs/ARCHITECTURE.md. Third-party and system headers (<...>) are not checked.
set(TOHO_LAYERS
  "include/toho:"
  "kernels:"
  "engine:include/toho kernels"
  "weights_format:include/toho"
  "runtime/math:include/toho"
  "runtime/core:include/toho runtime/math"
  "runtime/ops:include/toho engine kernels runtime/math runtime/core"
  "runtime/body:include/toho weights_format runtime/math"
  "runtime/object:include/toho weights_format runtime/math runtime/body"
  "runtime/export:include/toho weights_format runtime/math runtime/body runtime/object"
  "runtime/backends:include/toho engine kernels runtime/math runtime/core runtime/ops"
  "runtime/pipeline:include/toho weights_format runtime/math runtime/core runtime/ops runtime/body runtime/object runtime/export"
  "cli:include/toho weights_format runtime/math runtime/export"
  "python/bindings:include/toho"
)
