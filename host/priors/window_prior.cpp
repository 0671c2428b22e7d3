// Estimation and file I/O of the window prior (host/priors/window_prior.hpp): the mean and the
// covariance of the canonical windows, its top eigenvectors and the mean of the other eigenvalues.
#include "host/priors/window_prior.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>

#include "kernels/error.hpp"

namespace nrmf {

using Eigen::MatrixXd;
using Eigen::VectorXd;

void for_each_training_window(const std::vector<Trial>& trials, bool with_held_out, int length, int stride,
                              const std::function<void(const std::vector<Eigen::Vector3d>&, const WindowFrame&)>& visit) {
  for (const Trial& t : trials) {
    if (t.held_out() && !with_held_out) continue;
    const Motion& m = t.imported.motion;
    if (m.joints() != kCanonicalJoints || m.frames < length) continue;
    const std::vector<Eigen::Vector3d> pos = m.joint_positions();
    for (const WindowFrame& f : window_frames(length, kCanonicalJoints, pos.data(), m.frames, stride)) {
      bool frozen = false;
      for (int l = 0; l < length && !frozen; ++l) frozen = t.frozen[size_t(f.start + l)];
      if (!frozen) visit(pos, f);
    }
  }
}

WindowPrior estimate_window_prior(const std::vector<Trial>& trials, bool with_validation, int length, int rank, int stride,
                                  long* windows_used) {
  WindowPrior p;
  p.length = length;
  const int D = p.dimension();
  if (rank < 1 || rank >= D) throw Error("window prior: the rank must lie between 1 and the window's dimension");
  VectorXd sum = VectorXd::Zero(D);
  MatrixXd scatter = MatrixXd::Zero(D, D);
  long n = 0;
  constexpr int kChunk = 2048;  // windows per rank update, so the scatter grows by matrix products
  MatrixXd chunk(D, kChunk);
  int filled = 0;
  auto flush = [&] {
    if (filled == 0) return;
    scatter.selfadjointView<Eigen::Lower>().rankUpdate(chunk.leftCols(filled));
    filled = 0;
  };
  for_each_training_window(trials, with_validation, length, stride, [&](const std::vector<Eigen::Vector3d>& pos, const WindowFrame& f) {
    chunk.col(filled) = window_coordinates(p, f, pos.data());
    sum += chunk.col(filled);
    ++n;
    if (++filled == kChunk) flush();
  });
  flush();
  if (windows_used) *windows_used = n;
  if (n <= rank) return WindowPrior{};  // too little data for the rank: no prior, as for a model trained before it existed
  p.mean = sum / double(n);
  const MatrixXd C = (MatrixXd(scatter.selfadjointView<Eigen::Lower>()) - double(n) * p.mean * p.mean.transpose()) / double(n - 1);
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eig(C);
  // Eigen sorts eigenvalues ascending: the top `rank` are the last columns.
  p.basis = eig.eigenvectors().rightCols(rank).rowwise().reverse();
  p.variance = eig.eigenvalues().tail(rank).reverse();
  p.residual_variance = eig.eigenvalues().head(D - rank).mean();
  if (!(p.residual_variance > 0) || !(p.variance.minCoeff() > 0)) throw Error("window prior: the windows' covariance is degenerate");
  return p;
}

void write_window_prior(h5::File& h, const WindowPrior& p) {
  h.create_group("/window_prior");
  const long D = p.dimension(), k = p.variance.size();
  h.write("/window_prior/length", std::vector<int64_t>{p.length}, {1});
  h.write("/window_prior/mean", std::vector<double>(p.mean.data(), p.mean.data() + D), {p.length, p.joints, 3});
  h.write("/window_prior/basis", std::vector<double>(p.basis.data(), p.basis.data() + p.basis.size()), {k, D});
  h.write("/window_prior/variance", std::vector<double>(p.variance.data(), p.variance.data() + k), {k});
  h.write("/window_prior/residual_variance", std::vector<double>{p.residual_variance}, {1});
}

WindowPrior read_window_prior(const h5::File& h, const std::string& what) {
  std::vector<long> shape;
  WindowPrior p;
  const auto length = h.read_ints("/window_prior/length", &shape);
  // Bounds keep a corrupt file's declared sizes from asking for gigabytes.
  if (shape != std::vector<long>{1} || length[0] < 2 || length[0] > 200)
    throw Error(what + ": /window_prior/length must be one count of 2 to 200 frames");
  p.length = int(length[0]);
  const long D = p.dimension();
  const auto mean = h.read_doubles("/window_prior/mean", &shape);
  if (shape != std::vector<long>{p.length, p.joints, 3}) throw Error(what + ": /window_prior/mean must be length x 22 x 3");
  const auto var = h.read_doubles("/window_prior/variance", &shape);
  if (shape.size() != 1 || shape[0] < 1 || shape[0] >= D || shape[0] > 1024)
    throw Error(what + ": /window_prior/variance must hold 1 to min(1024, length x 66 - 1) values");
  const long k = shape[0];
  const auto basis = h.read_doubles("/window_prior/basis", &shape);
  if (shape != std::vector<long>{k, D}) throw Error(what + ": /window_prior/basis must be rank x (length x 66)");
  const auto rest = h.read_doubles("/window_prior/residual_variance", &shape);
  if (shape != std::vector<long>{1}) throw Error(what + ": /window_prior/residual_variance must be one value");
  p.mean = Eigen::Map<const VectorXd>(mean.data(), D);
  p.variance = Eigen::Map<const VectorXd>(var.data(), k);
  p.basis = Eigen::Map<const MatrixXd>(basis.data(), D, k);
  p.residual_variance = rest[0];
  if (!p.mean.allFinite() || !p.basis.allFinite() || !p.variance.allFinite() || !std::isfinite(p.residual_variance))
    throw Error(what + ": /window_prior holds a value that is not finite");
  if (!(p.variance.minCoeff() > 0) || !(p.residual_variance > 0)) throw Error(what + ": /window_prior's variances must be positive");
  if (!(p.basis.transpose() * p.basis).isApprox(MatrixXd::Identity(k, k), 1e-6))
    throw Error(what + ": /window_prior/basis does not have orthonormal columns");
  return p;
}

}  // namespace nrmf
