#pragma once
// numpy <-> C++ for the module: results leave as arrays over the engine's own vectors (no copy:
// the array's base owns or keeps alive the memory), arguments arrive as float32 vectors whose
// shape is checked here, with one toho::Error naming the argument when it is wrong.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <array>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <vector>

namespace toho::python {

namespace py = pybind11;

// An array over `values` that owns them: the vector moves into a capsule freed with the array.
template <typename T>
py::array own_array(std::vector<T>&& values, std::vector<py::ssize_t> shape) {
  auto* held = new std::vector<T>(std::move(values));
  py::capsule owner(held, [](void* p) { delete static_cast<std::vector<T>*>(p); });
  return py::array_t<T>(std::move(shape), held->data(), owner);
}

// A read-only array over memory `owner` keeps alive (a bound object holding the vector).
template <typename T>
py::array view_array(const T* data, std::vector<py::ssize_t> shape, py::handle owner) {
  py::array_t<T> array(std::move(shape), data, owner);
  py::detail::array_proxy(array.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return array;
}

// `value` as float32 values, C order, with exactly `count` elements in any shape whose element
// count matches (a (55, 6) pose and a flat 330 are both fine); the error names `what`.
std::vector<float> float_values(const py::handle& value, size_t count, const std::string& what);
// Any number of values, any shape.
std::vector<float> float_values(const py::handle& value, const std::string& what);
std::vector<double> double_values(const py::handle& value, const std::string& what);

template <size_t N>
std::array<float, N> float_array(const py::handle& value, const std::string& what) {
  const std::vector<float> v = float_values(value, N, what);
  std::array<float, N> out{};
  for (size_t i = 0; i < N; ++i) out[i] = v[i];
  return out;
}

// A path argument: str or os.PathLike.
std::string path_text(const py::handle& value);

}  // namespace toho::python
