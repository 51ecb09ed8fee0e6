#include "python/bindings/arrays.hpp"
#include "python/bindings/bindings.hpp"
#include "toho/error.hpp"
#include "toho/rotation.hpp"

namespace toho::python {

namespace {

// Applies `convert` to every group of `in` floats of `value` (shape (..., in) or (..., 3, 3)),
// giving shape (...) + out_shape.
template <size_t In, size_t Out, typename Convert>
py::array batched(const py::object& value, const std::string& what, std::vector<py::ssize_t> out_shape,
                  Convert convert) {
  const py::array array = py::array::ensure(value);
  if (!array) throw Error(what + ": expected an array of numbers");
  const size_t trailing = In == 9 ? 2 : 1;
  const bool ok = static_cast<size_t>(array.ndim()) >= trailing &&
                  (In == 9 ? array.shape(array.ndim() - 1) == 3 && array.shape(array.ndim() - 2) == 3
                           : array.shape(array.ndim() - 1) == static_cast<py::ssize_t>(In));
  if (!ok) throw Error(what + ": expected shape (..., " + (In == 9 ? std::string("3, 3") : std::to_string(In)) + ")");
  const std::vector<float> in = float_values(array, what);
  std::vector<float> out(in.size() / In * Out);
  for (size_t k = 0; k < in.size() / In; ++k) {
    std::array<float, In> a;
    std::copy_n(in.begin() + static_cast<std::ptrdiff_t>(k * In), In, a.begin());
    const std::array<float, Out> b = convert(a);
    std::copy(b.begin(), b.end(), out.begin() + static_cast<std::ptrdiff_t>(k * Out));
  }
  std::vector<py::ssize_t> shape(array.shape(), array.shape() + array.ndim() - trailing);
  shape.insert(shape.end(), out_shape.begin(), out_shape.end());
  return own_array(std::move(out), std::move(shape));
}

}  // namespace

void bind_rotation(py::module_& m) {
  m.def(
      "rotation_from_axis_angle",
      [](const py::object& axis_angle) {
        return batched<3, 9>(axis_angle, "axis_angle", {3, 3},
                             [](const AxisAngle& a) { return rotation_from_axis_angle(a); });
      },
      py::arg("axis_angle"), "(..., 3) axis-angle -> (..., 3, 3) rotation matrices.");
  m.def(
      "axis_angle_from_rotation",
      [](const py::object& rotation) {
        return batched<9, 3>(rotation, "rotation", {3}, [](const Matrix3& r) { return axis_angle_from_rotation(r); });
      },
      py::arg("rotation"), "(..., 3, 3) rotation matrices -> (..., 3) axis-angle (angle in [0, pi]).");
  m.def(
      "rot6d_from_rotation",
      [](const py::object& rotation) {
        return batched<9, 6>(rotation, "rotation", {6}, [](const Matrix3& r) { return rot6d_from_rotation(r); });
      },
      py::arg("rotation"), "(..., 3, 3) -> (..., 6): the first two rows (docs/MODEL.md, 'Conventions').");
}

}  // namespace toho::python
