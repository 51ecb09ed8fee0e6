#include "toho/tensor.hpp"

#include "runtime/tensor_storage.hpp"

namespace toho {

Tensor::Tensor(std::shared_ptr<runtime::TensorStorage> storage) : storage_(std::move(storage)) {}

size_t Tensor::size() const { return storage_ ? storage_->elements() : 0; }

}  // namespace toho
