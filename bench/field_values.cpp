// Writes one field's values and input gradients for a batch of raw inputs, so bench/torch_fields.py
// can check an independent PyTorch network against ours (docs/model-format.md).
// Run: build/field_values MODEL FIELD BACKEND IN.npy F.npy DFDX.npy  (BACKEND: reference | cpu)
#include <cstdio>
#include <exception>
#include <optional>
#include <string>

#include "host/model/model.hpp"
#include "host/io/npy.hpp"
#include "kernels/error.hpp"

using namespace nrmf;

int main(int argc, char** argv) {
  if (argc != 7) {
    std::fprintf(stderr, "usage: field_values MODEL pose|velocity|acceleration reference|cpu IN.npy F.npy DFDX.npy\n");
    return 1;
  }
  try {
    const Model model = load_model(argv[1]);
    const std::string field = argv[2], backend = argv[3];
    std::optional<FieldKind> kind;
    for (FieldKind k : {FieldKind::Pose, FieldKind::Velocity, FieldKind::Acceleration})
      if (field == field_name(k)) kind = k;
    if (!kind) throw Error("unknown field " + field);
    const mlp::FieldNet& net = model.field(*kind);
    const npy::Array in = npy::read(argv[4]);
    npy::require_shape(in, {-1, net.spec.joints, net.spec.in_dim}, argv[4]);
    const int n = int(in.shape[0]);
    std::vector<float> x(in.data.begin(), in.data.end()), f(n), g(x.size());
    auto e = backend == "reference" ? mlp::make_reference_evaluator(net) : mlp::make_fast_evaluator(net);
    e->forward_grad(x.data(), n, f.data(), g.data());
    npy::write({{long(n)}, std::vector<double>(f.begin(), f.end())}, argv[5]);
    npy::write({in.shape, std::vector<double>(g.begin(), g.end())}, argv[6]);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "field_values: error: %s\n", e.what());
    return 1;
  }
}
