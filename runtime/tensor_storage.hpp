#pragma once
// The backend-specific storage behind a toho::Tensor. Each backend derives its own and checks
// that every tensor it is given was made by it.
#include <cstddef>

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

}  // namespace toho::runtime
