// A rig nrmf reads only through a joint map, written from a canonical motion: the Mixamo fixture of
// the rig-output tests (names, centimetres, ZXY channels, unmapped fingers).
#pragma once

#include "host/import/source_profile.hpp"
#include "host/motion/motion_formats.hpp"

namespace nrmf::test {

// A walk on a Mixamo-named rig in centimetres, every joint's rotation channels in ZXY order (the
// root's position channels first), and an unmapped two-bone finger under each hand that curls
// over time.
inline bvh::File mixamo_rig(const Motion& m, const SourceProfile& map) {
  const bvh::File canon = bvh::parse(bvh::format(to_bvh(m)), "walk.bvh");
  bvh::File f;
  f.frame_time = canon.frame_time;
  f.frames = canon.frames;
  using C = bvh::Channel;
  for (const bvh::Joint& j : canon.joints) {
    bvh::Joint k = j;
    k.offset *= 100;
    const int c = canonical_body().index_of(j.name);
    if (c >= 0) k.name = map.map[size_t(c)].joint;
    if (!k.end_site) k.channels = {C::Zrotation, C::Xrotation, C::Yrotation};
    if (j.parent < 0) k.channels.insert(k.channels.begin(), {C::Xposition, C::Yposition, C::Zposition});
    f.joints.push_back(k);
  }
  for (const char* side : {"Left", "Right"}) {
    const int hand = f.index_of(std::string("mixamorig:") + side + "Hand");
    const double dir = side[0] == 'L' ? 1 : -1;
    f.joints.push_back({std::string("mixamorig:") + side + "HandIndex1",
                        hand,
                        Eigen::Vector3d(dir * 8, 0, 2),
                        {C::Zrotation, C::Xrotation, C::Yrotation},
                        false});
    const int i1 = int(f.joints.size()) - 1;
    f.joints.push_back({std::string("mixamorig:") + side + "HandIndex2",
                        i1,
                        Eigen::Vector3d(dir * 3, 0, 0),
                        {C::Zrotation, C::Xrotation, C::Yrotation},
                        false});
    f.joints.push_back(
        {std::string("mixamorig:") + side + "HandIndex2_end", int(f.joints.size()) - 1, Eigen::Vector3d(dir * 2, 0, 0), {}, true});
  }
  so3::EulerOrder zxy;
  so3::EulerOrder::parse("ZXY", zxy);
  const int nc = f.channel_count();
  const std::vector<int> first = f.first_channel();
  f.values.assign(size_t(f.frames) * nc, 0.0);
  std::vector<Quatd> r(canon.joints.size());
  std::vector<Eigen::Vector3d> t(canon.joints.size());
  for (int fr = 0; fr < f.frames; ++fr) {
    bvh::evaluate(canon, fr, r.data(), t.data());
    double* v = &f.values[size_t(fr) * nc];
    for (size_t j = 0; j < f.joints.size(); ++j) {
      if (f.joints[j].end_site) continue;
      Quatd q = j < canon.joints.size() ? r[j] : so3::exp_quat<double>(Eigen::Vector3d(0, 0, 0.3 + 0.02 * fr));
      int c = first[j];
      if (f.joints[j].parent < 0)
        for (int a = 0; a < 3; ++a) v[c++] = t[j][a] * 100;
      const Eigen::Vector3d e = so3::euler_from_matrix(zxy, so3::matrix_from_quat(q)) * (180 / M_PI);
      for (int a = 0; a < 3; ++a) v[c++] = e[a];
    }
  }
  return bvh::parse(bvh::format(f), "mixamo.bvh");
}

}  // namespace nrmf::test
