// Data set builder: the split rule, state rows against the motions, and reading back.
#include <gtest/gtest.h>

#include "host/motion/motion_formats.hpp"
#include "host/dataset/dataset.hpp"
#include "host/io/hdf5_file.hpp"
#include "host/motion/states.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"
#include "test_support.hpp"

using namespace nrmf;

TEST(Dataset, SplitRuleIsWholeTrialsEveryEighth) {
  int val = 0;
  for (int k = 0; k < 80; ++k) val += is_validation_trial(k);
  EXPECT_EQ(val, 10);
  EXPECT_TRUE(is_validation_trial(3));
  EXPECT_FALSE(is_validation_trial(0));
}

// The disjoint split holds out whole subjects and styles by file name, and tunes on the trials
// rule among the rest; the trials split never has a test part.
TEST(Dataset, DisjointSplitHoldsOutWholeSubjectsAndStyles) {
  for (const char* held : {"data/cmu/06_01.bvh", "data/cmu/06_15.bvh", "x/bandai_namco/dataset-1_walk-back_childish_001.bvh",
                           "bandai_namco/dataset-1_bow_giant_013.bvh", "bandai_namco/dataset-2_raise-up-both-hands_exhausted_018.bvh",
                           "bandai_namco_2/dataset-2_walk_exhausted_101.bvh"}) {
    EXPECT_TRUE(is_disjoint_test_file(held)) << held;
    for (int k = 0; k < 8; ++k) EXPECT_EQ(trial_part(held, k, Split::Disjoint), Part::Test) << held;
    EXPECT_NE(trial_part(held, 0, Split::Trials), Part::Test);
  }
  for (const char* kept : {"data/cmu/05_06.bvh", "data/cmu/16_06.bvh", "other/06_01.bvh", "bandai_namco/dataset-1_bow_chimpira_001.bvh",
                           "bandai_namco/dataset-2_walk_elderly_001.bvh", "bandai_namco/dataset-1_giant_walk_normal_001.bvh",
                           "bandai_namco/dataset-2_exhausted.bvh"}) {
    EXPECT_FALSE(is_disjoint_test_file(kept)) << kept;
    EXPECT_EQ(trial_part(kept, 3, Split::Disjoint), Part::Tune) << kept;
    EXPECT_EQ(trial_part(kept, 2, Split::Disjoint), Part::Train) << kept;
    EXPECT_EQ(trial_part(kept, 3, Split::Trials), Part::Tune) << kept;
  }
  EXPECT_EQ(parse_split("disjoint"), Split::Disjoint);
  EXPECT_EQ(std::string(part_name(Part::Tune, Split::Trials)), "validation");
  EXPECT_EQ(std::string(part_name(Part::Test, Split::Disjoint)), "test");
  EXPECT_THROW(parse_split("subjects"), Error);
}

// On the real data the disjoint split's test part is exactly CMU subject 06 and the three held-out
// styles, and no other trial of them trains; its states are stored apart.
TEST(Dataset, DisjointSplitOfTheSharedData) {
  const std::string data = test::data_file("cmu").empty() ? "" : test::data_dir();
  NRMF_REQUIRE_DATA(data);
  const auto dir = test::scratch("dataset_disjoint");
  DatasetOptions o;
  o.split = Split::Disjoint;
  o.data_dirs = {data};
  o.out = (dir / "set.h5").string();
  const DatasetSummary s = build_dataset(o);
  EXPECT_EQ(s.test_trials, 171);  // 15 CMU 06, 11 childish, 11 giant, 134 exhausted
  EXPECT_GT(s.validation_trials, s.test_trials);
  const h5::File h = h5::File::open(o.out);
  int cmu06 = 0;
  for (int i = 0; i < s.trials; ++i) {
    char g[32];
    std::snprintf(g, sizeof g, "/trials/%04d", i);
    const std::string source = h.attr_string(g, "source"), part = h.attr_string(g, "split");
    EXPECT_EQ(part == "test", is_disjoint_test_file(source)) << source;
    if (source.find("/cmu/06_") == std::string::npos) continue;
    ++cmu06;
    EXPECT_EQ(part, "test");
  }
  EXPECT_EQ(cmu06, 15);
  EXPECT_EQ(load_states(o.out, "test").rows, s.test_states);
  EXPECT_EQ(load_states(o.out, "tune").rows + s.test_states, s.validation_states);
  EXPECT_THROW(load_states(o.out, "validation"), Error);
  std::filesystem::remove_all(dir);
}

TEST(Dataset, BuildsStatesOfEveryTrialOnTheRightSide) {
  const auto dir = test::scratch("dataset");
  std::filesystem::create_directories(dir / "src");
  std::vector<int> frames;
  for (int i = 0; i < 9; ++i) {
    Motion m = synthetic_walk(20 + i);
    // Distinct motions, so rows can be traced back to their trial.
    for (auto& r : m.root) r.x() += i;
    bvh::write(to_bvh(m), (dir / "src" / ("trial_" + std::to_string(i) + ".bvh")).string());
    frames.push_back(m.frames);
  }
  DatasetOptions o;
  o.data_dirs = {(dir / "src").string()};
  o.out = (dir / "set.h5").string();
  o.command = "test";
  const DatasetSummary s = build_dataset(o);
  EXPECT_EQ(s.trials, 9);
  EXPECT_EQ(s.validation_trials, 1);
  long expect_train = 0;
  for (int i = 0; i < 9; ++i)
    if (!is_validation_trial(i)) expect_train += frames[i] - 2;
  EXPECT_EQ(s.train_states, expect_train);
  EXPECT_EQ(s.validation_states, frames[3] - 2);

  const StateSet val = load_states(o.out, "validation");
  ASSERT_EQ(val.rows, frames[3] - 2);
  for (long r = 0; r < val.rows; ++r) EXPECT_EQ(val.trial[r], 3);
  // Row 5 of the validation split is frame 5 of trial 3; compare with states computed here.
  const MotionStates st = compute_states(synthetic_walk(23));
  for (int j = 0; j < kModelledJoints; ++j) {
    const Quatd& q = st.theta[size_t(5) * kModelledJoints + j];
    EXPECT_NEAR(val.theta[(5 * kModelledJoints + j) * 4 + 0], q.w, 1e-12);
    EXPECT_NEAR(val.theta[(5 * kModelledJoints + j) * 4 + 3], q.z, 1e-12);
    EXPECT_NEAR(val.omega[(5 * kModelledJoints + j) * 3 + 1], st.omega[size_t(5) * kModelledJoints + j].y(), 1e-9);
    EXPECT_NEAR(val.acc[(5 * kModelledJoints + j) * 3 + 2], st.acc[size_t(5) * kModelledJoints + j].z(), 1e-6);
  }
  EXPECT_THROW(load_states(o.out, "test"), Error);
  std::filesystem::remove_all(dir);
}

TEST(Dataset, FrozenFramesHaveNoStates) {
  const std::string path = test::data_file("cmu/08_07.bvh");
  NRMF_REQUIRE_DATA(path);
  const auto dir = test::scratch("frozen");
  std::filesystem::create_directories(dir / "cmu");
  std::filesystem::copy_file(path, dir / "cmu" / "08_07.bvh");
  DatasetOptions o;
  o.data_dirs = {(dir / "cmu").string()};
  o.out = (dir / "set.h5").string();
  build_dataset(o);
  const StateSet s = load_states(o.out, "train");
  // Source frames 1-6 are frozen: output frames 0 and 1 (times of source frames 1 and 5).
  ASSERT_GT(s.rows, 0);
  EXPECT_GE(s.frame[0], 2);
  std::filesystem::remove_all(dir);
}

TEST(Dataset, JointSpeedLimitLeavesOutTheStatesBesideAFlip) {
  // A twist flip: from frame 12 on, the left hip turns 170 degrees more about its bone and the
  // knee turns back, so no joint moves but the hip's step 11 -> 12 is 89 rad/s.
  Trial t;
  t.imported.motion = synthetic_walk(30);
  Motion& m = t.imported.motion;
  const int T = m.frames, hip = 1, knee = 4;
  const Eigen::Vector3d bone = m.skeleton.offsets[size_t(knee)].normalized();
  const Quatd flip = so3::exp_quat(Eigen::Vector3d(bone * (170 * M_PI / 180)));
  for (int f = 12; f < T; ++f) {
    m.rotation(f, hip) = m.rotation(f, hip) * flip;
    m.rotation(f, knee) = flip.conjugate() * m.rotation(f, knee);
  }
  t.frozen.assign(size_t(T), false);
  const std::vector<Trial> trials = {t};
  const StateSet all = collect_states(trials, false);
  EXPECT_EQ(all.rows, T - 2);
  // Rows 10 and 11 read step 11 -> 12; row 12's pose follows it. The walk itself stays below 30 rad/s.
  const StateSet kept = collect_states(trials, false, 30);
  ASSERT_EQ(kept.rows, T - 5);
  for (long r = 0; r < kept.rows; ++r) EXPECT_TRUE(kept.frame[r] < 10 || kept.frame[r] > 12) << kept.frame[r];
  // The flip leaves every joint where it was.
  const auto before = synthetic_walk(30).joint_positions(), after = m.joint_positions();
  for (size_t k = 0; k < before.size(); ++k) EXPECT_LT((before[k] - after[k]).norm(), 1e-9);
}

TEST(Dataset, MissingDirectoryIsAnError) {
  DatasetOptions o;
  o.data_dirs = {"/nonexistent/dir"};
  o.out = "/tmp/never.h5";
  EXPECT_THROW(build_dataset(o), Error);
  EXPECT_FALSE(std::filesystem::exists("/tmp/never.h5"));
}
