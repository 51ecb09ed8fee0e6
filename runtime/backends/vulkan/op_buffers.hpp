#pragma once
// One Vulkan op's storage buffers, each operand listed once, in binding order, with what its
// kernel does to it. From that one list come the bindings, their count (for the pipeline's
// kernel interface, and checked against it) and the tensors the command stream keeps alive.
#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "engine/command_stream.hpp"
#include "engine/pipeline_cache.hpp"
#include "toho/tensor.hpp"

namespace toho::runtime {

class OpBuffers {
 public:
  // `op` names the op in errors; a string literal.
  explicit OpBuffers(const char* op) : op_(op) {}
  OpBuffers(const OpBuffers&) = delete;
  OpBuffers& operator=(const OpBuffers&) = delete;

  // Each call binds the next binding. Writes and read-writes bind alike (the hazard tracker
  // orders both as writes); the two names say what the kernel does.
  OpBuffers& read(const Tensor* tensor) { return bind(true, tensor, Access::read); }
  OpBuffers& write(const Tensor* tensor) { return bind(true, tensor, Access::write); }
  OpBuffers& read_write(const Tensor* tensor) { return bind(true, tensor, Access::read_write); }
  // An operand the op may lack. Vulkan wants every binding valid: an absent one gets the
  // stand-in's buffer, with this binding's access, and the kernel leaves it alone there.
  OpBuffers& read_if(bool present, const Tensor* tensor) { return bind(present, tensor, Access::read); }
  OpBuffers& write_if(bool present, const Tensor* tensor) { return bind(present, tensor, Access::write); }
  // Makes the operand listed last the stand-in for the absent ones, before or after it.
  OpBuffers& stand_in_for_absent();

  template <typename Push>
  engine::KernelInterface interface() const {
    return {count_, sizeof(Push)};
  }
  // Throws toho::Error naming the op when `pipeline` takes another number of buffers or of push
  // constant bytes, or when an absent operand has no stand-in.
  void check(const engine::ComputePipeline& pipeline, size_t push_bytes) const;
  std::span<const engine::BufferBinding> bindings() const { return {bindings_.data(), count_}; }
  // Keeps the present operands alive until the device is done with the commands recorded so far.
  void keep_alive(engine::CommandStream& stream) const;

 private:
  enum class Access { read, write, read_write };
  static constexpr uint32_t kMaxBindings = 16;  // what a descriptor set of the command stream holds

  OpBuffers& bind(bool present, const Tensor* tensor, Access access);
  [[noreturn]] void fail(const std::string& what) const;

  const char* op_;
  std::array<const Tensor*, kMaxBindings> tensors_{};  // null where the operand is absent
  std::array<engine::BufferBinding, kMaxBindings> bindings_{};
  uint32_t count_ = 0;
  const Tensor* stand_in_ = nullptr;
  bool absent_ = false;  // whether any operand is
};

}  // namespace toho::runtime
