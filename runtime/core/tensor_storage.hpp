#pragma once
// The backend-specific storage behind a toho::Tensor. Each backend derives its own and checks
// that every tensor it is given was made by it.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "toho/tensor.hpp"

namespace toho::runtime {

class TensorStorage {
 public:
  TensorStorage(const void* owner, size_t elements) : owner_(owner), elements_(elements) {}
  virtual ~TensorStorage() = default;
  TensorStorage(const TensorStorage&) = delete;
  TensorStorage& operator=(const TensorStorage&) = delete;

  const void* owner() const { return owner_; }
  size_t elements() const { return elements_; }

 private:
  const void* owner_;
  size_t elements_;
};

// The checks every backend makes before copying between the host and `tensor`: a valid
// handle, made by `owner`, at least `elements` long. Returns the storage; throws toho::Error
// "<backend> backend: <op> ..." otherwise.
TensorStorage& checked_host_transfer(const Tensor& tensor, const void* owner, size_t elements, std::string_view backend,
                                     std::string_view op);

// The check every op makes of each operand: present, made by `owner`, at least `needed`
// elements. Throws toho::Error "<op>: operand '<name>' ..." otherwise.
void check_operand(std::string_view op, const Tensor* tensor, std::string_view name, uint64_t needed, const void* owner,
                   std::string_view backend);

}  // namespace toho::runtime
