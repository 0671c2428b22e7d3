// Source skeleton profiles: the SMPL-22 mapping tables of the data README, units and reference poses.
#include "host/import/source_profile.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "host/io/json_text.hpp"
#include "host/io/text_file.hpp"
#include "kernels/error.hpp"

namespace nrmf {

namespace {

SourceProfile cmu() {
  SourceProfile p;
  p.name = "cmu";
  p.metres_per_unit = 0.0254 / 0.45;  // CMU ASF length unit (data README)
  p.reference = ReferencePose::ZeroRotation;
  const char* m[kCanonicalJoints] = {"Hips",        "LeftUpLeg",    "RightUpLeg",    "LowerBack", "LeftLeg",     "RightLeg",
                                     "Spine",       "LeftFoot",     "RightFoot",     "Neck",      "LeftToeBase", "RightToeBase",
                                     "Neck1",       "LeftShoulder", "RightShoulder", "Head",      "LeftArm",     "RightArm",
                                     "LeftForeArm", "RightForeArm", "LeftHand",      "RightHand"};
  for (int j = 0; j < kCanonicalJoints; ++j) p.map[j] = {m[j], ""};
  return p;
}

SourceProfile bandai() {
  SourceProfile p;
  p.name = "bandai";
  p.metres_per_unit = 0.01;
  p.reference = ReferencePose::Fixed;
  p.fixed_alignment = {
#include "host/import/bandai_alignment.inc"
  };
  const char* m[kCanonicalJoints] = {"Hips",       "UpperLeg_L", "UpperLeg_R", "Spine", "LowerLeg_L", "LowerLeg_R",
                                     "Spine",      "Foot_L",     "Foot_R",     "Chest", "Toes_L",     "Toes_R",
                                     "Neck",       "Shoulder_L", "Shoulder_R", "Head",  "UpperArm_L", "UpperArm_R",
                                     "LowerArm_L", "LowerArm_R", "Hand_L",     "Hand_R"};
  for (int j = 0; j < kCanonicalJoints; ++j) p.map[j] = {m[j], ""};
  p.map[6].midpoint_to = "Chest";  // spine2: midpoint of Spine and Chest (data README)
  return p;
}

SourceProfile canonical() {
  SourceProfile p;
  p.name = "canonical";
  p.metres_per_unit = 1.0;
  p.reference = ReferencePose::Identity;
  for (int j = 0; j < kCanonicalJoints; ++j) p.map[j] = {canonical_body().names[j], ""};
  return p;
}

std::vector<std::string> missing_joints(const bvh::File& f, const SourceProfile& p) {
  std::vector<std::string> out;
  for (const auto& s : p.map) {
    if (f.index_of(s.joint) < 0) out.push_back(s.joint);
    if (!s.midpoint_to.empty() && f.index_of(s.midpoint_to) < 0) out.push_back(s.midpoint_to);
  }
  return out;
}

std::string joined(const std::vector<std::string>& names, size_t most) {
  std::string s;
  for (size_t i = 0; i < names.size() && i < most; ++i) s += (i ? ", " : "") + names[i];
  if (names.size() > most) s += ", ... (" + std::to_string(names.size()) + " in all)";
  return s;
}

// The shipped map (maps/*.json) all of whose joints the file has, or empty.
std::string fitting_shipped_map(const bvh::File& f) {
  std::error_code ec;
  const std::filesystem::path dir = std::filesystem::path(NRMF_SOURCE_DIR) / "maps";
  std::vector<std::string> maps;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec))
    if (e.path().extension() == ".json") maps.push_back(e.path().string());
  std::sort(maps.begin(), maps.end());
  for (const std::string& m : maps) try {
      if (missing_joints(f, read_joint_map(m)).empty()) return m;
    } catch (const Error&) {
    }
  return "";
}

}  // namespace

SourceProfile detect_profile(const bvh::File& f, const std::string& source, bool derive_alignment) {
  SourceProfile closest;
  std::vector<std::string> closest_missing;
  for (SourceProfile p : {canonical(), cmu(), bandai()}) {
    const std::vector<std::string> missing = missing_joints(f, p);
    if (missing.empty()) {
      if (derive_alignment && p.reference == ReferencePose::Fixed) p.reference = ReferencePose::NeutralFrame;
      return p;
    }
    if (closest.name.empty() || missing.size() < closest_missing.size()) closest = p, closest_missing = missing;
  }
  int joints = 0;
  for (const auto& j : f.joints) joints += j.end_site ? 0 : 1;
  // A shipped map whose joints are all in the file is the likely cure: name it.
  const std::string fits = fitting_shipped_map(f);
  if (!fits.empty())
    throw Error(source + ": a skeleton nrmf reads through a joint map (root '" + f.joints[0].name + "', " + std::to_string(joints) +
                " joints); pass --map " + fits);
  throw Error(source + ": unsupported skeleton (root '" + f.joints[0].name + "', " + std::to_string(joints) + " joints; closest " +
              closest.name + ", which lacks " + joined(closest_missing, 6) +
              "); supported: canonical SMPL-22, CMU-31, Bandai-22, or any skeleton with a joint map (--map MAP.json, docs/import.md)");
}

SourceProfile read_joint_map(const std::string& path) {
  const nlohmann::json j = io::parse_json_object(io::read_file(path), path);
  if (!j.contains("joints") || !j["joints"].is_object()) throw Error(path + ": a joint map needs a \"joints\" object");
  SourceProfile p;
  if (j.contains("name") && !j["name"].is_string()) throw Error(path + ": \"name\" must be a string");
  p.name = j.value("name", std::string("map"));
  const nlohmann::json unit = j.value("metres_per_unit", nlohmann::json(1.0));
  if (!unit.is_number() || !(unit.get<double>() > 0 && unit.get<double>() < 1e3))
    throw Error(path + ": \"metres_per_unit\" must be a positive number");
  p.metres_per_unit = unit.get<double>();
  if (j.contains("reference") && !j["reference"].is_string()) throw Error(path + ": \"reference\" must be a string");
  const std::string ref = j.value("reference", std::string("t-pose"));
  if (ref == "t-pose")
    p.reference = ReferencePose::ZeroRotation;
  else if (ref == "neutral-frame")
    p.reference = ReferencePose::NeutralFrame;
  else
    throw Error(path + ": \"reference\" must be \"t-pose\" (the all-zero rotations are a T-pose) or \"neutral-frame\"");
  // "up" and "forward" are source axes; the rows of `axes` are where X, Y, Z come from.
  auto axis = [&](const char* key, const char* fallback) {
    if (j.contains(key) && !j[key].is_string()) throw Error(path + ": \"" + key + "\" must be an axis such as \"+z\"");
    const std::string a = j.value(key, std::string(fallback));
    const bool neg = !a.empty() && a[0] == '-';
    const std::string n = !a.empty() && (a[0] == '-' || a[0] == '+') ? a.substr(1) : a;
    if (n != "x" && n != "y" && n != "z") throw Error(path + ": \"" + key + "\" must be one of +x, -x, +y, -y, +z, -z");
    Eigen::Vector3d v = Eigen::Vector3d::Unit(n == "x" ? 0 : n == "y" ? 1 : 2);
    return Eigen::Vector3d(neg ? -v : v);
  };
  const Eigen::Vector3d up = axis("up", "+y"), forward = axis("forward", "+z");
  if (std::abs(up.dot(forward)) > 0.5) throw Error(path + ": \"up\" and \"forward\" must be different axes");
  p.axes.row(0) = up.cross(forward);
  p.axes.row(1) = up;
  p.axes.row(2) = forward;
  std::vector<std::string> absent;
  for (int k = 0; k < kCanonicalJoints; ++k) {
    const std::string& name = canonical_body().names[size_t(k)];
    if (!j["joints"].contains(name) || !j["joints"][name].is_string() || j["joints"][name].get<std::string>().empty())
      absent.push_back(name);
    else
      p.map[size_t(k)] = {j["joints"][name].get<std::string>(), ""};
  }
  if (!absent.empty()) throw Error(path + ": the map names no source joint for " + joined(absent, 6));
  for (const auto& [key, _] : j["joints"].items())
    if (canonical_body().index_of(key) < 0) throw Error(path + ": '" + key + "' is not a canonical joint (docs/import.md lists them)");
  return p;
}

void require_mapped_joints(const bvh::File& f, const SourceProfile& p, const std::string& source) {
  const std::vector<std::string> missing = missing_joints(f, p);
  if (!missing.empty()) throw Error(source + ": the joint map's " + joined(missing, 6) + " not in the file");
}

}  // namespace nrmf
