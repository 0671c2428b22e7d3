// The body-scale normalisation of denoise (host/tto/body_scale): the training subjects' height
// chain from the model's library, and denoising equivariant to the body's size with it (a clip
// c times larger comes back c times the result), which the run at the body's own size is not.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "host/model/backend.hpp"
#include "host/model/model.hpp"
#include "host/motion/synthetic.hpp"
#include "host/report/motion_metrics.hpp"
#include "host/tto/body_scale.hpp"
#include "host/tto/denoise.hpp"

using namespace nrmf;
using Eigen::Vector3d;

TEST(BodyScale, TheChainAndTheTrainingSubjectsSize) {
  std::vector<double> b(22, 0.0);
  b[3] = b[6] = b[9] = b[12] = b[15] = 0.1;
  b[4] = 0.4, b[5] = 0.42, b[7] = 0.38, b[8] = 0.4;
  EXPECT_NEAR(tto::height_chain(b), 0.5 + 0.8, 1e-12);
  const Model model = load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const double ref = tto::training_height_chain(model);
  // Adult subjects: pelvis to head plus a leg between 1 and 1.6 m; the canonical body is larger.
  EXPECT_GT(ref, 1.0);
  EXPECT_LT(ref, 1.6);
  const double canonical = tto::height_chain(model.skeleton.bone_lengths());
  EXPECT_NEAR(tto::body_scale(model, model.skeleton.bone_lengths()), ref / canonical, 1e-12);
  for (double& x : b) x *= 100;  // centimetres read as metres: clamped, not believed
  EXPECT_EQ(tto::body_scale(model, b), 0.5);
  Model bare = model;
  bare.motion_library.reset();
  EXPECT_EQ(tto::body_scale(bare, b), 1.0);
}

TEST(BodyScale, ThePriorBodyIsTheNearestTrainingSubjectWhenNoneIsNear) {
  const Model model = load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  // The training subjects' median body is near one of them: the priors see it as it is.
  EXPECT_TRUE(tto::prior_bones(model, tto::training_bones(model)).empty());
  // The canonical (SMPL-like) body is not: its spine, neck and collars are unlike any subject's.
  const std::vector<double> own = model.skeleton.bone_lengths();
  const std::vector<double> prior = tto::prior_bones(model, own);
  ASSERT_EQ(prior.size(), own.size());
  // Scaled so its legs are the clip's (a length no joint convention changes).
  auto leg = [](const std::vector<double>& b) { return b[4] + b[5] + b[7] + b[8]; };
  EXPECT_NEAR(leg(prior), leg(own), 1e-12);
  double moved = 0;
  for (size_t j = 0; j < own.size(); ++j) moved += std::pow(prior[j] - own[j], 2);
  EXPECT_GT(std::sqrt(moved) / tto::height_chain(own), 0.5 * tto::kOwnBodyWithin);
  // That subject's own proportions are within reach of themselves, at any size.
  std::vector<double> larger = prior;
  for (double& x : larger) x *= 1.3;
  EXPECT_TRUE(tto::prior_bones(model, larger).empty());
  Model bare = model;
  bare.motion_library.reset();
  EXPECT_TRUE(tto::prior_bones(bare, own).empty());
}

TEST(BodyScale, DenoisingABodyCTimesLargerGivesCTimesTheResult) {
  const Model model = load_model(std::string(NRMF_SOURCE_DIR) + "/models/nrmf.h5");
  const FieldSet fields = cpu_field_set(model);
  const Motion walk = synthetic_walk(45);
  std::vector<Vector3d> y = walk.joint_positions();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0, 0.03);
  for (auto& p : y) p += Vector3d(g(rng), g(rng), g(rng));
  tto::DenoiseOptions o;
  // The priors whose result follows its input smoothly (the velocity and acceleration fields make
  // a denoise chaotic in its last digits: docs/changelog.md), fewer iterations for the test.
  o.priors.use = tto::parse_priors("pose,rotation,window,score");
  o.stage1_iterations = o.stage2_iterations = 40;
  const tto::TaskResult base = tto::denoise(model, fields, y, walk.frames, o);
  for (double c : {1.2, 0.85}) {
    std::vector<Vector3d> yc(y);
    for (auto& p : yc) p *= c;
    const tto::TaskResult scaled = tto::denoise(model, fields, yc, walk.frames, o);
    double worst = 0;
    for (size_t i = 0; i < y.size(); ++i) worst = std::max(worst, (scaled.joints[i] / c - base.joints[i]).norm());
    EXPECT_LT(worst, 1e-6) << "scale " << c;
    EXPECT_NEAR(scaled.motion.skeleton.bone_lengths()[4] / c, base.motion.skeleton.bone_lengths()[4], 1e-9);
    // At the body's own size the larger body is another problem for the windowed priors.
    tto::DenoiseOptions own = o;
    own.normalise_body_scale = false;
    const tto::TaskResult kept = tto::denoise(model, fields, yc, walk.frames, own);
    double moved = 0;
    for (size_t i = 0; i < y.size(); ++i) moved = std::max(moved, (kept.joints[i] / c - base.joints[i]).norm());
    EXPECT_GT(moved, 1e-4) << "scale " << c;
  }
}
