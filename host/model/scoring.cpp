// Scoring a motion frame by frame with the three fields.
#include "host/model/scoring.hpp"

#include "host/motion/states.hpp"
#include "kernels/error.hpp"

namespace nrmf {

FrameScores score_motion(const Model& model, const FieldSet& fields, const Motion& m) {
  if (!m.skeleton.same_topology(model.skeleton)) throw Error("the motion's skeleton is not the model's");
  const MotionStates st = compute_states(m);
  FrameScores out;
  const int J = st.joints;
  for (int k = 0; k < 3; ++k) {
    const FieldKind kind = FieldKind(k);
    const int rows = std::max(0, st.frames - k);
    const int D = field_in_dim(kind) * J;
    std::vector<float> x(size_t(rows) * D), f(rows);
    for (int t = 0; t < rows; ++t)
      field_features(kind, &st.theta[size_t(t) * J], k >= 1 ? &st.omega[size_t(t) * J] : nullptr, k >= 2 ? &st.acc[size_t(t) * J] : nullptr,
                     st.fps, &x[size_t(t) * D]);
    if (rows > 0) fields[kind].forward(x.data(), rows, f.data());
    (k == 0 ? out.pose : k == 1 ? out.velocity : out.acceleration) = f;
  }
  return out;
}

}  // namespace nrmf
