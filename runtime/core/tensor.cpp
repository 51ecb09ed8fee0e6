#include "toho/tensor.hpp"

#include "runtime/core/tensor_storage.hpp"

#include <string>

#include "toho/error.hpp"

namespace toho {

Tensor::Tensor(std::shared_ptr<runtime::TensorStorage> storage) : storage_(std::move(storage)) {}

size_t Tensor::size() const { return storage_ ? storage_->elements() : 0; }

}  // namespace toho

namespace toho::runtime {

TensorStorage& checked_host_transfer(const Tensor& tensor, const void* owner, size_t elements, std::string_view backend,
                                     std::string_view op) {
  const std::string where = std::string(backend) + " backend: " + std::string(op);
  if (!tensor.valid()) throw Error(where + " of an empty tensor handle");
  if (tensor.storage()->owner() != owner) throw Error(where + " of a tensor that another backend created");
  if (elements > tensor.size()) {
    const char* preposition = op == "write" ? " elements into a tensor of " : " elements from a tensor of ";
    throw Error(where + " of " + std::to_string(elements) + preposition + std::to_string(tensor.size()));
  }
  return *tensor.storage();
}

void check_operand(std::string_view op, const Tensor* tensor, std::string_view name, uint64_t needed, const void* owner,
                   std::string_view backend) {
  const std::string where = std::string(op) + ": operand '" + std::string(name) + "'";
  if (tensor == nullptr || !tensor->valid()) throw Error(where + " is missing");
  if (tensor->storage()->owner() != owner) {
    throw Error(where + " was not created by this " + std::string(backend) + " backend");
  }
  if (tensor->size() < needed) {
    throw Error(where + " has " + std::to_string(tensor->size()) + " elements, the layout needs " +
                std::to_string(needed));
  }
}

}  // namespace toho::runtime
