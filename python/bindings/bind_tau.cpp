#include <pybind11/stl.h>

#include "python/bindings/arrays.hpp"
#include "python/bindings/bindings.hpp"
#include "toho/error.hpp"
#include "toho/tau_schedule.hpp"

namespace toho::python {

namespace {

py::array tau_array(std::vector<float>&& tau) {
  const auto n = static_cast<py::ssize_t>(tau.size());
  return own_array(std::move(tau), {n});
}

}  // namespace

void bind_tau(py::module_& m) {
  m.attr("max_tau_frames") = max_tau_frames;
  m.def(
      "tau_uniform", [](uint32_t frames) { return tau_array(tau_uniform(frames)); }, py::arg("frames"),
      "i / (frames - 1): the network's native schedule.");
  m.def(
      "tau_from_duration", [](double seconds, double fps) { return tau_array(tau_from_duration(seconds, fps)); },
      py::arg("seconds"), py::arg("fps"), "round(seconds * fps) + 1 uniform frames.");
  m.def(
      "tau_speed", [](uint32_t base_frames, double speed) { return tau_array(tau_speed(base_frames, speed)); },
      py::arg("base_frames"), py::arg("speed"), "Speed 2 plays the segment in half the frames.");
  m.def(
      "tau_dense_start", [](uint32_t frames, double ratio) { return tau_array(tau_dense_start(frames, ratio)); },
      py::arg("frames"), py::arg("ratio"), "Geometric intervals: ratio > 1 starts slowly.");
  m.def(
      "tau_dense_end", [](uint32_t frames, double ratio) { return tau_array(tau_dense_end(frames, ratio)); },
      py::arg("frames"), py::arg("ratio"), "The mirror image of tau_dense_start.");
  m.def(
      "tau_speed_curve",
      [](const std::vector<std::pair<double, double>>& points, uint32_t frames) {
        std::vector<SpeedPoint> knots;
        for (const auto& [tau, speed] : points) knots.push_back({tau, speed});
        return tau_array(tau_speed_curve(knots, frames));
      },
      py::arg("points"), py::arg("frames"),
      "Frames equally spaced in time under a piecewise-linear speed: points [(tau, speed), ...] from tau 0 to 1.");
  m.def(
      "tau_explicit", [](const py::object& values) { return tau_array(tau_explicit(double_values(values, "values"))); },
      py::arg("values"), "Given values, each in [0, 1], any order.");
  m.def(
      "parse_tau_spec", [](const std::string& spec) { return tau_array(parse_tau_spec(spec)); }, py::arg("spec"),
      "The CLI's text form: N, uniform:N, list:..., speed:S@N, dense-start:N:Q, dense-end:N:Q, curve:...@N, "
      "duration:S@F.");
  m.def(
      "validate_tau",
      [](const py::object& tau, const std::string& what) { validate_tau(float_values(tau, what), what); },
      py::arg("tau"), py::arg("what") = "tau", "Raises toho.Error unless every value is in [0, 1].");
}

}  // namespace toho::python
