// 3DPW's sequences for the fit2d benchmark (threedpw.hpp).
#include "host/benchmark/threedpw.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "host/io/npy.hpp"
#include "host/io/npz.hpp"
#include "host/motion/keypoint_formats.hpp"
#include "kernels/error.hpp"
#include "kernels/so3/so3.hpp"

namespace nrmf::benchmark {

namespace fs = std::filesystem;
using Eigen::Matrix3d;
using Eigen::Vector3d;

namespace {

std::string quoted(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

// scripts/convert_3dpw.py src dst; its one error line becomes ours.
void convert_pickles(const fs::path& src, const fs::path& dst) {
  const std::string cmd = "/usr/bin/python3 " + quoted(std::string(NRMF_SOURCE_DIR) + "/scripts/convert_3dpw.py") + " " +
                          quoted(src.string()) + " " + quoted(dst.string()) + " 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) throw Error("3DPW: cannot run /usr/bin/python3 to read the pickles (Debian: apt-get install python3-numpy)");
  std::string out;
  std::array<char, 512> buf{};
  while (fgets(buf.data(), int(buf.size()), p)) out += buf.data();
  const int status = pclose(p);
  if (status == 0) return;
  while (!out.empty() && (out.back() == '\n' || out.back() == '\r')) out.pop_back();
  const size_t line = out.rfind('\n');
  std::string last = line == std::string::npos ? out : out.substr(line + 1);
  if (last.rfind("nrmf: error: ", 0) == 0) last = last.substr(13);
  throw Error(last.empty() ? "3DPW: the pickle converter failed (/usr/bin/python3 with numpy is needed)" : last);
}

std::vector<std::string> files_with(const fs::path& dir, const std::string& ext) {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().extension() == ext && e.path().string().find(".tmp.") == std::string::npos)
      out.push_back(e.path().string());
  std::sort(out.begin(), out.end());
  return out;
}

npy::Array member(const npz::Members& f, const std::string& key, const std::string& source) {
  return npz::numeric_member(f, key, source, "no '" + key + "' (convert 3DPW's pickles with scripts/convert_3dpw.py)");
}

}  // namespace

std::vector<std::string> threedpw_sequence_files(const std::string& dir, const std::string& split, const std::string& cache_dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw Error("--3dpw " + dir + ": not a folder");
  const fs::path nested = fs::path(dir) / "sequenceFiles" / split;
  const fs::path pickles = fs::is_directory(nested, ec) ? nested : fs::path(dir);
  if (!files_with(pickles, ".pkl").empty()) {
    convert_pickles(pickles, cache_dir);
    return files_with(cache_dir, ".npz");
  }
  std::vector<std::string> npz = files_with(dir, ".npz");
  if (npz.empty()) throw Error("--3dpw " + dir + ": no sequenceFiles/" + split + "/*.pkl, *.pkl or converted *.npz in it");
  return npz;
}

std::vector<Vector3d> threedpw_vertices(const SmplModel& body, const ThreedpwSequence& s, const ThreedpwPerson& p, int frame) {
  std::vector<Vector3d> v =
      skin_smpl(body, p.shape, &p.local[size_t(frame) * 24], std::min<int>(24, int(body.joints)), p.pelvis[size_t(frame)]);
  for (Vector3d& x : v) x = s.turn * x;
  return v;
}

Matrix3d upright_from_cameras(const std::vector<Matrix3d>& R) {
  Vector3d up = Vector3d::Zero();
  for (const Matrix3d& r : R) up -= r.transpose().col(1);
  if (up.norm() < 1e-9) return Matrix3d::Identity();
  return Eigen::Quaterniond::FromTwoVectors(up.normalized(), Vector3d::UnitY()).toRotationMatrix();
}

ThreedpwSequence read_threedpw_sequence(const std::string& path, const SmplModel& body) {
  const npz::Members f = npz::read(path);
  ThreedpwSequence s;
  s.name = fs::path(path).stem().string();
  const npy::Array poses_cam = member(f, "cam_poses", path), K = member(f, "cam_intrinsics", path), persons = member(f, "persons", path);
  npy::require_shape(poses_cam, {-1, 4, 4}, path + ":cam_poses");
  npy::require_shape(K, {3, 3}, path + ":cam_intrinsics");
  s.frames = int(poses_cam.shape[0]);
  if (s.frames < 3) throw Error(path + ": " + std::to_string(s.frames) + " frames; a fit needs at least 3");
  std::vector<Matrix3d> R(size_t(s.frames));
  std::vector<Vector3d> t(size_t(s.frames));
  for (int k = 0; k < s.frames; ++k) {
    const double* m = &poses_cam.data[size_t(k) * 16];
    R[size_t(k)] << m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10];
    t[size_t(k)] = Vector3d(m[3], m[7], m[11]);
    if (!(R[size_t(k)] * R[size_t(k)].transpose()).isApprox(Matrix3d::Identity(), 1e-4))
      throw Error(path + ": cam_poses[" + std::to_string(k) + "] is not a rotation and translation");
  }
  s.turn = upright_from_cameras(R);
  for (int k = 0; k < s.frames; ++k) {
    Camera c;
    c.fx = K.data[0], c.fy = K.data[4], c.cx = K.data[2], c.cy = K.data[5];
    c.width = int(std::lround(2 * c.cx)), c.height = int(std::lround(2 * c.cy));
    c.R = R[size_t(k)] * s.turn.transpose();
    c.t = t[size_t(k)];
    s.cameras.push_back(c);
  }
  const int P = int(persons.data.at(0));
  for (int p = 0; p < P; ++p) {
    const std::string n = std::to_string(p);
    const npy::Array poses = member(f, "poses_" + n, path), trans = member(f, "trans_" + n, path), kp = member(f, "poses2d_" + n, path),
                     valid = member(f, "campose_valid_" + n, path), betas = member(f, "betas_" + n, path),
                     gender = member(f, "gender_" + n, path);
    npy::require_shape(poses, {s.frames, 72}, path + ":poses_" + n);
    npy::require_shape(trans, {s.frames, 3}, path + ":trans_" + n);
    npy::require_shape(kp, {s.frames, 3, 18}, path + ":poses2d_" + n);
    npy::require_shape(valid, {s.frames}, path + ":campose_valid_" + n);
    ThreedpwPerson person;
    person.gender = int(gender.data.at(0));
    person.betas.assign(betas.data.begin(), betas.data.begin() + std::min<long>(10, long(betas.data.size())));
    person.shape = shape_smpl(body, person.betas);
    // poses2d is (frames, 3, 18): x row, y row, confidence row.
    npy::Array coco{{s.frames, 18, 3}, std::vector<double>(size_t(s.frames) * 54)};
    for (int k = 0; k < s.frames; ++k)
      for (int j = 0; j < 18; ++j)
        for (int c = 0; c < 3; ++c)
          coco.data[size_t(k) * 54 + size_t(j) * 3 + size_t(c)] = kp.data[size_t(k) * 54 + size_t(c) * 18 + size_t(j)];
    person.keypoints = canonical_keypoints(coco, KeypointFormat::Coco18, path + ":poses2d_" + n).data;
    std::vector<Quatd> local(24);
    std::vector<Vector3d> joints;
    for (int k = 0; k < s.frames; ++k) {
      int seen = 0;
      for (int j = 0; j < 18; ++j) seen += coco.data[size_t(k) * 54 + size_t(j) * 3 + 2] > 0.3;
      person.valid.push_back(valid.data[size_t(k)] > 0.5 && seen > 6);
      for (int j = 0; j < 24; ++j) {
        const double* a = &poses.data[size_t(k) * 72 + size_t(3 * j)];
        local[size_t(j)] = so3::exp_quat(Vector3d(a[0], a[1], a[2]));
      }
      const Vector3d pelvis =
          person.shape.joints[0] + Vector3d(trans.data[size_t(k) * 3], trans.data[size_t(k) * 3 + 1], trans.data[size_t(k) * 3 + 2]);
      skin_smpl(body, person.shape, local.data(), std::min<int>(24, int(body.joints)), pelvis, &joints);
      for (int j = 0; j < kCanonicalJoints; ++j) person.joints.push_back(s.turn * joints[size_t(j)]);
      person.local.insert(person.local.end(), local.begin(), local.end());
      person.pelvis.push_back(pelvis);
    }
    s.persons.push_back(std::move(person));
  }
  return s;
}

}  // namespace nrmf::benchmark
