// The device buffers' layout and the weight repacking of device_layout.hpp.
#include "kernels/vulkan/device_layout.hpp"

#include <algorithm>

#include "kernels/error.hpp"

namespace nrmf::vk {

namespace {

uint32_t round_up(uint32_t x, uint32_t m) { return (x + m - 1) / m * m; }

DevLayer pack(const mlp::LayerView& v, int seg_a, size_t& size) {
  DevLayer d;
  d.src = v;
  d.in_a = uint32_t(seg_a);
  d.pa = round_up(d.in_a, 4), d.rs = d.pa + round_up(uint32_t(v.in - seg_a), 4), d.cols = round_up(uint32_t(v.out), 4);
  d.w = uint32_t(size);
  size += size_t(d.rs) * v.out;
  d.wt = uint32_t(size);
  size += size_t(d.cols) * v.in;
  d.b = uint32_t(size);
  size += round_up(uint32_t(v.out), 4);
  return d;
}

}  // namespace

DeviceLayout::DeviceLayout(const mlp::FieldNet& n, uint64_t max_work_bytes, uint32_t max_capacity) {
  const auto& s = n.spec;
  J = s.joints, I = s.in_dim, F = s.enc_out, H = s.enc_hidden, D = s.input_size(), L = int(n.dec.size());
  for (capacity = max_capacity;; capacity /= 2) {
    ld = capacity + 16;
    const size_t C = ld;
    work_floats = 0;
    A1.clear(), S1.clear(), GA1.clear(), DA.clear(), DS.clear(), GD.clear();
    auto take = [&](size_t count) {
      const uint32_t o = uint32_t(work_floats);
      work_floats += (count + 3) / 4 * 4;
      return o;
    };
    mean = take(D), scale = take(D), zeros = take(D), ones = take(1), zero_rows = take(C * F);
    X = take(C * D), XN = take(C * D);
    for (int j = 0; j < J; ++j) A1.push_back(take(C * H)), S1.push_back(take(C * H)), GA1.push_back(take(C * H));
    HC = take(C * J * F), S2 = take(C * J * F), GHC = take(C * J * F);
    for (int l = 0; l < L; ++l) {
      const size_t w = size_t(n.dec[l].out);
      DA.push_back(take(C * w)), DS.push_back(take(C * w)), GD.push_back(take(C * w));
    }
    GXN = take(C * D), DFDX = take(C * D);
    DONE = take(C), LAST = take(C), FINAL = take(C), ITERS = take(C), INIT = take(C), PREV = take(C * D);
    // Offsets travel as floats in the table and as texel indices: both exact below 2^24.
    if (uint64_t(work_floats) * 4 <= max_work_bytes && work_floats / 4 < (size_t(1) << 24)) break;
    if (capacity <= 64) throw Error("vulkan: the network's work buffer does not fit the device's limits at 64 samples");
  }

  for (int j = 0; j < J; ++j) {
    enc1.push_back(pack(n.enc1[j], I, param_floats));
    enc2.push_back(pack(n.enc2[j], H, param_floats));
  }
  for (int l = 0; l < L; ++l) dec.push_back(pack(n.dec[l], n.dec[l].in, param_floats));
  table = uint32_t(param_floats / 4);
  param_floats += size_t(12) * J;
  if (param_floats >= (size_t(1) << 24)) throw Error("vulkan: network too large for the device layout");
}

size_t DeviceLayout::staging_floats() const {
  // In: the normalisation, the inputs, the projection's flags. Out: values, gradients or moved
  // inputs, the projection's results. Each piece rounds up to 4 floats.
  return 2 * size_t(capacity) * D + 8 * size_t(capacity) + 4 * size_t(D) + 64;
}

void DeviceLayout::write_weights(const mlp::FieldNet& net, float* out) const {
  for (const auto* layers : {&enc1, &enc2, &dec})
    for (const DevLayer& d : *layers) {
      const mlp::LayerView& v = d.src;
      std::fill(out + d.w, out + d.b, 0.0f);
      for (int o = 0; o < v.out; ++o) {
        float* row = out + d.w + size_t(o) * d.rs;
        const float* src = net.params.data() + v.w + size_t(o) * v.in;
        std::copy(src, src + d.in_a, row);
        std::copy(src + d.in_a, src + v.in, row + d.pa);
        for (int k = 0; k < v.in; ++k) out[d.wt + size_t(k) * d.cols + o] = src[k];
      }
      std::copy(net.params.data() + v.b, net.params.data() + v.b + v.out, out + d.b);
    }
}

void DeviceLayout::write_table(const mlp::FieldNet& net, float* out) const {
  for (int j = 0; j < J; ++j) {
    const DevLayer &e1 = enc1[j], &e2 = enc2[j];
    const float row[12] = {float(e1.w / 4),
                           float(e1.b),
                           float(e2.w / 4),
                           float(e2.b),
                           float(A1[j] / 4),
                           float(S1[j] / 4),
                           float(GA1[j] / 4),
                           float(net.spec.parents[j]),
                           float(e1.wt / 4),
                           float(e2.wt / 4),
                           0.0f,
                           0.0f};
    std::copy(row, row + 12, out + size_t(table) * 4 + size_t(j) * 12);
  }
}

}  // namespace nrmf::vk
