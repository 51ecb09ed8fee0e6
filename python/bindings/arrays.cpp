#include "python/bindings/arrays.hpp"

#include "toho/error.hpp"

namespace toho::python {

namespace {

template <typename T>
py::array_t<T, py::array::c_style | py::array::forcecast> numbers(const py::handle& value, const std::string& what) {
  if (value.is_none()) throw Error(what + " is None, expected numbers");
  // ensure() converts (lists, float64 arrays) or gives a null array, with the error cleared.
  auto array = py::array_t<T, py::array::c_style | py::array::forcecast>::ensure(value);
  if (!array) throw Error(what + ": expected an array of numbers, got " + std::string(py::str(py::type::of(value))));
  return array;
}

template <typename T>
std::vector<T> values_of(const py::handle& value, const std::string& what) {
  const auto array = numbers<T>(value, what);
  return std::vector<T>(array.data(), array.data() + array.size());
}

std::string shape_text(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < array.ndim(); ++d) {
    text += (d ? ", " : "") + std::to_string(array.shape(d));
  }
  return text + (array.ndim() == 1 ? ",)" : ")");
}

}  // namespace

std::vector<float> float_values(const py::handle& value, size_t count, const std::string& what) {
  const auto array = numbers<float>(value, what);
  if (static_cast<size_t>(array.size()) != count) {
    throw Error(what + " has shape " + shape_text(array) + " (" + std::to_string(array.size()) + " values), expected " +
                std::to_string(count) + " values");
  }
  return std::vector<float>(array.data(), array.data() + array.size());
}

std::vector<float> float_values(const py::handle& value, const std::string& what) {
  return values_of<float>(value, what);
}

std::vector<double> double_values(const py::handle& value, const std::string& what) {
  return values_of<double>(value, what);
}

std::string path_text(const py::handle& value) { return py::str(py::module_::import("os").attr("fspath")(value)); }

}  // namespace toho::python
