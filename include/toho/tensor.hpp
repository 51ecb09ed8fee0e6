#pragma once
// A backend-owned buffer of fp32 elements. Copying a Tensor copies the handle, not the data;
// the storage lives as long as any handle, or any recorded command that uses it.
#include <cstddef>
#include <memory>

namespace toho {

namespace runtime {
class TensorStorage;
}

class Tensor {
 public:
  Tensor() = default;
  explicit Tensor(std::shared_ptr<runtime::TensorStorage> storage);

  size_t size() const;
  bool valid() const { return storage_ != nullptr; }
  runtime::TensorStorage* storage() const { return storage_.get(); }
  const std::shared_ptr<runtime::TensorStorage>& shared_storage() const { return storage_; }

 private:
  std::shared_ptr<runtime::TensorStorage> storage_;
};

}  // namespace toho
