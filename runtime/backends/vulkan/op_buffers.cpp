#include "runtime/backends/vulkan/op_buffers.hpp"

#include <string>

#include "runtime/backends/vulkan/vulkan_tensor_storage.hpp"
#include "toho/error.hpp"

namespace toho::runtime {

OpBuffers& OpBuffers::bind(bool present, const Tensor* tensor, Access access) {
  if (count_ == kMaxBindings) fail("more than " + std::to_string(kMaxBindings) + " buffers");
  if (present && tensor == nullptr) fail("binding " + std::to_string(count_) + " has no tensor");
  const bool write = access != Access::read;
  if (present) {
    tensors_[count_] = tensor;
    bindings_[count_] = {slice_of(tensor), write};
  } else {
    absent_ = true;
    tensors_[count_] = nullptr;
    bindings_[count_] = {stand_in_ != nullptr ? slice_of(stand_in_) : engine::BufferSlice{}, write};
  }
  ++count_;
  return *this;
}

OpBuffers& OpBuffers::stand_in_for_absent() {
  if (count_ == 0 || tensors_[count_ - 1] == nullptr || stand_in_ != nullptr) {
    fail("the stand-in must be one present operand");
  }
  stand_in_ = tensors_[count_ - 1];
  // Absent operands listed before it.
  for (uint32_t i = 0; i < count_; ++i) {
    if (tensors_[i] == nullptr) bindings_[i].slice = slice_of(stand_in_);
  }
  return *this;
}

void OpBuffers::check(const engine::ComputePipeline& pipeline, size_t push_bytes) const {
  if (count_ != pipeline.interface.storage_buffers) {
    fail("kernel " + pipeline.name + " takes " + std::to_string(pipeline.interface.storage_buffers) +
         " buffers, the op lists " + std::to_string(count_));
  }
  if (push_bytes != pipeline.interface.push_constant_bytes) {
    fail("kernel " + pipeline.name + " takes " + std::to_string(pipeline.interface.push_constant_bytes) +
         " bytes of push constants, the op gives " + std::to_string(push_bytes));
  }
  if (absent_ && stand_in_ == nullptr) fail("an absent operand has no stand-in");
}

void OpBuffers::fail(const std::string& what) const { throw Error("vulkan " + std::string(op_) + ": " + what); }

void OpBuffers::keep_alive(engine::CommandStream& stream) const {
  for (uint32_t i = 0; i < count_; ++i) {
    if (tensors_[i] != nullptr) stream.keep_alive(tensors_[i]->shared_storage());
  }
}

}  // namespace toho::runtime
