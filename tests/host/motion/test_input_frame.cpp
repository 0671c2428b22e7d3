// --units and --up: the conversion to metres and Y up, the body height, and the refusals that
// name the likely cause (millimetres, centimetres, a Z-up world) or let a lying body be.
#include <gtest/gtest.h>

#include "host/motion/input_frame.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"

using namespace nrmf;
using Eigen::Vector3d;

namespace {

std::string error_of(const std::vector<Vector3d>& joints, int frames, const InputFrame& f, const std::string& cure = "") {
  try {
    check_human_body(joints, frames, "x.npy", f, cure);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(InputFrame, HeightIsTheCanonicalBodysHeadToAnkles) {
  const Motion m = synthetic_walk(30);
  const Skeleton& s = m.skeleton;
  // Head to pelvis along the spine, pelvis to the ankles along each leg (their mean).
  double want = 0;
  for (int j : {15, 12, 9, 6, 3}) want += s.offsets[size_t(j)].norm();
  for (int j : {1, 4, 7, 2, 5, 8}) want += 0.5 * s.offsets[size_t(j)].norm();
  EXPECT_NEAR(body_height(m.joint_positions(), m.frames), want, 1e-9);
  EXPECT_GT(want, 1.0);
  EXPECT_LT(want, 2.0);
}

TEST(InputFrame, UnitsAndAxesConvertExactlyAndAreRefusedWithTheCure) {
  const Motion m = synthetic_walk(30);
  const std::vector<Vector3d> metres = m.joint_positions();
  const int T = m.frames;
  EXPECT_EQ(error_of(metres, T, {}), "");
  // Millimetres, centimetres, inches: named, with the flag that converts; converted, accepted
  // and equal to the metres to the bit (mm, cm) or to rounding (in).
  for (const auto& [unit, scale, word] : std::vector<std::tuple<std::string, double, std::string>>{
           {"mm", 1000.0, "millimetres"}, {"cm", 100.0, "centimetres"}, {"in", 1 / 0.0254, "inches"}}) {
    std::vector<Vector3d> j = metres;
    for (auto& p : j) p *= scale;
    const std::string e = error_of(j, T, {});
    EXPECT_NE(e.find("looks like " + word), std::string::npos) << e;
    EXPECT_NE(e.find("--units " + unit), std::string::npos) << e;
    const InputFrame f = parse_input_frame(unit, "");
    apply_input_frame(f, j);
    EXPECT_EQ(error_of(j, T, f), "");
    double worst = 0;
    for (size_t i = 0; i < j.size(); ++i) worst = std::max(worst, (j[i] - metres[i]).norm());
    EXPECT_LT(worst, unit == "in" ? 1e-12 : 1e-15) << unit;
  }
  // A body of 0.01 m is no unit's: said as such.
  std::vector<Vector3d> tiny = metres;
  for (auto& p : tiny) p *= 1e-5;
  EXPECT_NE(error_of(tiny, T, {}).find("outside a human range"), std::string::npos);
  // Z up (AMASS), and upside down: named with --up; turned, exactly the Y-up joints.
  for (const std::string up : {"z", "-y", "x", "-z"}) {
    const InputFrame f = parse_input_frame("", up);
    std::vector<Vector3d> turned = metres;
    for (auto& p : turned) p = f.to_y_up.transpose() * p;  // the world as that axis would have it
    const std::string e = error_of(turned, T, {});
    EXPECT_NE(e.find("--up " + up), std::string::npos) << up << ": " << e;
    apply_input_frame(f, turned);
    EXPECT_EQ(error_of(turned, T, f), "");
    for (size_t i = 0; i < turned.size(); ++i) EXPECT_EQ(turned[i], metres[i]) << up;
  }
  EXPECT_THROW(parse_input_frame("furlong", ""), Error);
  EXPECT_THROW(parse_input_frame("", "up"), Error);
}

TEST(InputFrame, ALyingBodyIsNotTakenForAnotherAxisAndAMapsUnitIsNamed) {
  const Motion m = synthetic_walk(30);
  const int T = m.frames;
  // Lying along a diagonal of the floor: no axis dominates, nothing is said.
  const Eigen::Matrix3d lie =
      (Eigen::AngleAxisd(M_PI / 4, Vector3d::UnitY()) * Eigen::AngleAxisd(M_PI / 2, Vector3d::UnitX())).toRotationMatrix();
  std::vector<Vector3d> lying = m.joint_positions();
  for (auto& p : lying) p = lie * p;
  EXPECT_EQ(error_of(lying, T, {}), "");
  // A BVH read through a map whose unit is wrong: the cure is the map's.
  std::vector<Vector3d> quarter = m.joint_positions();
  for (auto& p : quarter) p *= 0.25;
  InputFrame f;
  f.metres_per_unit = 0.0025;
  const std::string e = error_of(quarter, T, f, "fix the map's metres_per_unit, or pass --units");
  EXPECT_NE(e.find("centimetres"), std::string::npos) << e;
  EXPECT_NE(e.find("map's metres_per_unit, or pass --units cm"), std::string::npos) << e;
}
