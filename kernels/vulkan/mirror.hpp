// A device buffer with the host's way in and out of it (DESIGN §7): mapped shared memory, or
// device-local memory behind a host-visible staging buffer whose copies ride in the same command
// buffer as the dispatches. The evaluator writes and reads regions the same way on both.
#pragma once

#include <memory>
#include <vector>

#include "kernels/vulkan/compute.hpp"
#include "kernels/vulkan/recorder.hpp"

namespace nrmf::vk {

class Mirror {
 public:
  // floats: the device buffer's size; staging_floats: the most one submission moves in and out
  // together (unused without staging).
  Mirror(Context& c, size_t floats, size_t staging_floats);
  const Buffer& device() const { return *device_; }
  bool staged() const { return staging_ != nullptr; }

  // Host memory whose contents reach floats [off, off + n) of the device buffer when the commands
  // recorded so far run: write it before the submission. Mapped: the buffer itself.
  float* put(Recorder& rec, size_t off, size_t n);
  // After the submission and finish(), dst holds floats [off, off + n) as the commands left them.
  void get(Recorder& rec, size_t off, size_t n, float* dst);
  void zero(Recorder& rec);
  // After the submission: completes the gets and frees the staging space.
  void finish();

 private:
  float* take(size_t n);
  std::unique_ptr<Buffer> device_, staging_;
  size_t cursor_ = 0;
  struct Pending {
    size_t from, n;
    float* to;
  };
  std::vector<Pending> pending_;
};

}  // namespace nrmf::vk
