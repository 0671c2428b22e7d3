// Mapped or staged access to a device buffer (mirror.hpp).
#include "kernels/vulkan/mirror.hpp"

#include <cstring>

#include "kernels/error.hpp"

namespace nrmf::vk {

Mirror::Mirror(Context& c, size_t floats, size_t staging_floats) {
  device_ = std::make_unique<Buffer>(c, floats * 4, c.staging() ? Placement::Device : Placement::Shared);
  if (c.staging()) staging_ = std::make_unique<Buffer>(c, staging_floats * 4, Placement::Host);
}

float* Mirror::take(size_t n) {
  // Copies start on 16-byte boundaries, as the regions they go to do.
  const size_t at = cursor_;
  cursor_ += (n + 3) / 4 * 4;
  if (cursor_ * 4 > staging_->bytes()) throw Error("vulkan: a submission moves more than its staging buffer holds");
  return staging_->data() + at;
}

float* Mirror::put(Recorder& rec, size_t off, size_t n) {
  if (!staging_) return device_->data() + off;
  float* p = take(n);
  rec.copy(staging_->handle(), device_->handle(), VkBufferCopy{size_t(p - staging_->data()) * 4, off * 4, n * 4});
  return p;
}

void Mirror::get(Recorder& rec, size_t off, size_t n, float* dst) {
  if (!staging_) {
    pending_.push_back({off, n, dst});
    return;
  }
  float* p = take(n);
  const size_t at = size_t(p - staging_->data());
  rec.copy(device_->handle(), staging_->handle(), VkBufferCopy{off * 4, at * 4, n * 4});
  pending_.push_back({at, n, dst});
}

void Mirror::zero(Recorder& rec) {
  if (staging_)
    rec.fill_zero(device_->handle());
  else
    std::memset(device_->data(), 0, device_->bytes());
}

void Mirror::finish() {
  const float* src = staging_ ? staging_->data() : device_->data();
  for (const Pending& p : pending_) std::memcpy(p.to, src + p.from, p.n * 4);
  pending_.clear();
  cursor_ = 0;
}

}  // namespace nrmf::vk
