#pragma once
// The module's parts, one per concept of the public API, each adding its classes and functions
// to the module (module.cpp calls them in an order where every type is bound before it is used
// in a signature).
#include <pybind11/pybind11.h>

namespace toho::python {

namespace py = pybind11;

void bind_context(py::module_& m);    // Context, Backend, list_devices
void bind_model(py::module_& m);      // Model, load_model, default_model, init_model
void bind_body(py::module_& m);       // Body, procedural_body, load_smplx, preset_pose
void bind_object(py::module_& m);     // Object, builtin_object, load_object, object_from_*
void bind_rotation(py::module_& m);   // axis-angle, matrices, 6D
void bind_tau(py::module_& m);        // the τ schedules
void bind_generator(py::module_& m);  // Request, Motion, Generator
void bind_inbetween(py::module_& m);  // SegmentKeyframes, Inbetweener, InbetweenMotion, Frames
void bind_export(py::module_& m);     // write_glb, write_amass_npz, write_motion_json

}  // namespace toho::python
