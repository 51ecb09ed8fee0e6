#pragma once
// The model and body as the module holds them, and the arguments that name them: shared so that
// a Generator, and every Motion it made (for its exports), keeps what it was made from alive.
#include <pybind11/pybind11.h>

#include <memory>
#include <string>

#include "toho/body.hpp"
#include "toho/model.hpp"
#include "toho/motion_export.hpp"

namespace toho::python {

namespace py = pybind11;

struct ModelHandle {
  std::shared_ptr<const Model> model;
  std::string name;       // the file, or the embedded default model's file name
  bool embedded = false;  // the library's default model
  MotionModelInfo info() const;
};

// None: the embedded default model (loaded once per process); a str or os.PathLike: that
// toho-weights file; a toho.Model: itself.
std::shared_ptr<ModelHandle> model_argument(const py::handle& model);
// None: the procedural body; a str or os.PathLike: a SMPL-X .npz; a toho.Body: itself.
std::shared_ptr<BodyModel> body_argument(const py::handle& body);

}  // namespace toho::python
