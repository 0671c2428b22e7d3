// Units and up axis of user input: conversion and the human-body check (input_frame.hpp).
#include "host/motion/input_frame.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "kernels/error.hpp"

namespace nrmf {

using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

constexpr double kMinHeight = 0.5, kMaxHeight = 2.5;

struct Unit {
  const char* name;
  const char* word;
  double metres;
};
constexpr Unit kUnits[] = {
    {"m", "metres", 1.0}, {"cm", "centimetres", 0.01}, {"mm", "millimetres", 0.001}, {"in", "inches", 0.0254}, {"ft", "feet", 0.3048}};

// Rotations taking each named axis onto +Y (the others kept right-handed).
Matrix3d axis_to_y(const std::string& up) {
  Matrix3d R;
  if (up == "y" || up == "+y" || up.empty())
    R.setIdentity();
  else if (up == "z" || up == "+z")
    R << 1, 0, 0, 0, 0, 1, 0, -1, 0;  // (x, y, z) -> (x, z, -y): AMASS's Z up
  else if (up == "-z")
    R << 1, 0, 0, 0, 0, -1, 0, 1, 0;
  else if (up == "x" || up == "+x")
    R << 0, -1, 0, 1, 0, 0, 0, 0, 1;  // +X -> +Y
  else if (up == "-x")
    R << 0, 1, 0, -1, 0, 0, 0, 0, 1;
  else if (up == "-y")
    R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  else
    throw Error("--up must be y, z, x, -y, -z or -x (where the body's head points), found '" + up + "'");
  return R;
}

double median(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::nth_element(v.begin(), v.begin() + ptrdiff_t(v.size() / 2), v.end());
  return v[v.size() / 2];
}

std::string fixed(double x, int digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", digits, x);
  return b;
}

}  // namespace

InputFrame parse_input_frame(const std::string& units, const std::string& up) {
  InputFrame f;
  if (!units.empty()) {
    const Unit* u = std::find_if(std::begin(kUnits), std::end(kUnits), [&](const Unit& x) { return units == x.name; });
    if (u == std::end(kUnits)) throw Error("--units must be m, cm, mm, in or ft, found '" + units + "'");
    f.metres_per_unit = u->metres;
    f.units_given = true;
  }
  f.to_y_up = axis_to_y(up);
  f.up_given = !up.empty();
  return f;
}

void apply_input_frame(const InputFrame& frame, std::vector<Vector3d>& joints) {
  if (!frame.units_given && !frame.up_given) return;
  // Dividing by a whole number of units per metre (100, 1000) undoes a user's x * 1000 to the bit
  // where multiplying by 0.001 would not; the axis turns only permute and negate.
  const double per_metre = 1.0 / frame.metres_per_unit;
  const bool whole = std::abs(per_metre - std::round(per_metre)) < 1e-9;
  for (Vector3d& p : joints)
    if (p.allFinite()) p = frame.to_y_up * (whole ? Vector3d(p / std::round(per_metre)) : Vector3d(p * frame.metres_per_unit));
}

double body_height(const std::vector<Vector3d>& joints, int frames) {
  // Canonical joints: the spine pelvis-spine1-spine2-spine3-neck-head, each leg hip-knee-ankle.
  static const int kSpine[][2] = {{0, 3}, {3, 6}, {6, 9}, {9, 12}, {12, 15}};
  static const int kLegs[2][3][2] = {{{0, 1}, {1, 4}, {4, 7}}, {{0, 2}, {2, 5}, {5, 8}}};
  const int J = int(joints.size()) / std::max(frames, 1);
  auto bone = [&](int a, int b) {
    std::vector<double> v;
    for (int t = 0; t < frames; ++t) {
      const Vector3d d = joints[size_t(t * J + b)] - joints[size_t(t * J + a)];
      if (d.allFinite()) v.push_back(d.norm());
    }
    return median(v);
  };
  double h = 0;
  for (const auto& b : kSpine) h += bone(b[0], b[1]);
  double legs = 0;
  for (const auto& leg : kLegs)
    for (const auto& b : leg) legs += 0.5 * bone(b[0], b[1]);
  return h + legs;
}

void check_human_body(const std::vector<Vector3d>& joints, int frames, const std::string& source, const InputFrame& frame,
                      const std::string& units_cure) {
  const double h = body_height(joints, frames);
  if (!std::isfinite(h)) return;  // nothing seen to measure: the task's own checks speak
  if (h < kMinHeight || h > kMaxHeight) {
    const std::string cure = units_cure.empty() ? "--units" : units_cure;
    const std::string measured = source + ": the body is " + fixed(h, h < 10 ? 2 : 0) + " m tall";
    // The unit that makes it about 1.7 m, among the ones motion files are written in.
    const Unit* best = nullptr;
    for (const Unit& u : kUnits) {
      const double scaled = h * u.metres / frame.metres_per_unit;
      if (scaled >= kMinHeight && scaled <= kMaxHeight &&
          (!best || std::abs(std::log(scaled / 1.7)) < std::abs(std::log(h * best->metres / frame.metres_per_unit / 1.7))))
        best = &u;
    }
    if (best && units_cure.empty())
      throw Error(measured + ", which looks like " + best->word + ": divide by " + fixed(1.0 / best->metres, best->metres < 0.1 ? 0 : 4) +
                  " or pass --units " + best->name);
    if (best) throw Error(measured + ", which looks like a file in " + best->word + ": " + cure + " " + best->name);
    throw Error(measured + ", outside a human range (0.5-2.5 m): check the file's length unit (" + cure + ")");
  }
  if (frame.up_given) return;
  const int J = int(joints.size()) / std::max(frames, 1);
  Vector3d sum = Vector3d::Zero();
  int n = 0;
  for (int t = 0; t < frames; ++t) {
    const Vector3d d = joints[size_t(t * J + 15)] - 0.5 * (joints[size_t(t * J + 7)] + joints[size_t(t * J + 8)]);
    if (d.allFinite() && d.norm() > 1e-9) sum += d.normalized(), ++n;
  }
  if (n == 0) return;
  const Vector3d d = sum / n;
  if (d.y() > 0.5) return;
  int k = 0;
  d.cwiseAbs().maxCoeff(&k);
  if (std::abs(d[k]) < 0.8) return;  // no clear axis: a body lying or tumbling is its own business
  const std::string sign = d[k] > 0 ? "" : "-";
  throw Error(source + ": the up axis looks like " + (d[k] > 0 ? "+" : "-") + char('Z' - 2 + k) +
              " (feet to head along it in most frames; nrmf expects +Y): pass --up " + sign + char('z' - 2 + k) +
              " to turn it, or --up y if the body lies down");
}

void to_metres_y_up(std::vector<Vector3d>& joints, int frames, const std::string& source, const std::string& units, const std::string& up) {
  const InputFrame frame = parse_input_frame(units, up);
  apply_input_frame(frame, joints);
  check_human_body(joints, frames, source, frame);
}

}  // namespace nrmf
