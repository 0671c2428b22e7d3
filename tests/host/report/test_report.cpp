// Reports (host/report/): SVG plots hold what they were given, the viewer page carries its data,
// and in headless Chromium the page draws a skeleton and redraws when the slider moves.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "cli_support.hpp"
#include "host/io/scene_sdf.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/synthetic.hpp"
#include "host/report/plots.hpp"
#include "host/report/viewer.hpp"
#include "kernels/error.hpp"
#include "test_support.hpp"

using namespace nrmf;
using namespace nrmf::test;

namespace {

size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = 0; (p = s.find(what, p)) != std::string::npos; p += what.size()) ++n;
  return n;
}

report::Scene walk_scene(int frames) {
  const Motion m = synthetic_walk(frames);
  report::Scene s;
  s.title = "walk";
  s.parents = m.skeleton.parents;
  s.feet = {10, 11};
  s.tracks = {{"truth", "#888888", m.joint_positions()}, {"other", "#4e79a7", synthetic_walk(frames + 5).joint_positions()}};
  s.tracks[1].joints.resize(s.tracks[0].joints.size());
  return s;
}

}  // namespace

TEST(Plots, LinePlotDrawsEverySeriesAndBreaksAtGaps) {
  const std::string svg = report::line_plot("t <&>", "frame", "mm", {{"a", "red", {1, 2, 3, 4}}, {"b", "blue", {4, NAN, 2, 1}}});
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_EQ(count(svg, "<path"), 2u);
  EXPECT_EQ(count(svg, "M"), 3u) << "series b restarts after its NaN";  // "M" only starts path segments here
  EXPECT_NE(svg.find("t &lt;&amp;&gt;"), std::string::npos) << "titles are escaped";
  EXPECT_EQ(count(svg, "<svg"), count(svg, "</svg>"));
}

TEST(Plots, BarChartHasOneBarPerLabelAndSeries) {
  const std::string svg =
      report::bar_chart("per joint", "mm", {"hip", "knee", "ankle"}, {{"a", "red", {1, 2, 3}}, {"b", "blue", {3, 2, 1}}});
  EXPECT_EQ(count(svg, "<title>"), 6u);
  EXPECT_NE(svg.find("<title>knee b: 2</title>"), std::string::npos);
}

TEST(Viewer, PageCarriesItsDataAndNeedsNoNetwork) {
  const report::Scene s = walk_scene(30);
  const std::string html = report::viewer_html(s);
  const size_t a = html.find("id=\"data\">") + 10, b = html.find("</script>", a);
  const auto data = nlohmann::json::parse(html.substr(a, b - a));
  ASSERT_EQ(data["tracks"].size(), 2u);
  EXPECT_EQ(data["tracks"][0]["p"].size(), 30u * 22 * 3);
  EXPECT_NEAR(data["tracks"][0]["p"][4].get<double>(), s.tracks[0].joints[1].y(), 5e-4);
  for (const char* remote : {"http://", "https://", "src=\"//"}) EXPECT_EQ(html.find(remote), std::string::npos) << remote;
  EXPECT_THROW(report::viewer_html(report::Scene{}), Error);
  // The page's script is host/report/viewer.js as it is in the tree, embedded whole at build time.
  const std::string js = io::read_file(std::string(NRMF_SOURCE_DIR) + "/host/report/viewer.js");
  EXPECT_GT(js.size(), 1000u);
  EXPECT_NE(html.find("<script>" + js + "</script>"), std::string::npos);
}

// Headless Chromium (Debian `chromium`): fails in CI when it is missing, skips visibly elsewhere.
TEST(Viewer, DrawsASkeletonAndTheSliderChangesThePicture) {
  NRMF_REQUIRE_CHROMIUM();
  const fs::path dir = scratch("viewer");
  const fs::path page = dir / "view.html";
  write_text(page, report::viewer_html(walk_scene(60)));
  const auto st = viewer_selftest(page);
  ASSERT_FALSE(st.is_null());
  EXPECT_EQ(st["frames"], 60);
  EXPECT_EQ(st["tracks"], 2);
  EXPECT_GT(st["drawn_center_pixels"].get<int>(), 500) << "no skeleton in the middle of the canvas";
  EXPECT_GT(st["changed_pixels"].get<int>(), 200) << "moving the slider did not change the picture";
  EXPECT_EQ(st["frame_after"], 30);
  // A page without tracks to move would not change: the same check on a still motion.
  report::Scene still = walk_scene(60);
  for (auto& t : still.tracks)
    for (size_t i = 0; i < t.joints.size(); ++i) t.joints[i] = t.joints[i % 22];
  write_text(page, report::viewer_html(still));
  const auto st2 = viewer_selftest(page);
  ASSERT_FALSE(st2.is_null());
  EXPECT_LT(st2["changed_pixels"].get<int>(), 100) << "a still motion changed when the slider moved: the check is not measuring frames";
  EXPECT_GT(st2["drawn_center_pixels"].get<int>(), 500);
  fs::remove_all(dir);
}

TEST(Viewer, FollowsALongWalkMarksTheGapAndShowsTheCamera) {
  NRMF_REQUIRE_CHROMIUM();
  const fs::path dir = scratch("viewer_follow");
  const fs::path page = dir / "view.html";
  // A walk that covers 15 m: a camera fixed on the scene's centre would see it start huge and end
  // tiny (or cropped); the page follows it and keeps the floor grid under it.
  report::Scene s = walk_scene(150);
  for (auto& t : s.tracks)
    for (size_t i = 0; i < t.joints.size(); ++i) t.joints[i].z() += 0.1 * double(i / 22);
  s.marks = {{50, 80}};
  Camera cam;
  cam.R << 1, 0, 0, 0, -1, 0, 0, 0, -1;
  cam.t = Eigen::Vector3d(0, 1, 20);
  std::vector<double> kp;
  for (const auto& p : s.tracks[0].joints) {
    const Eigen::Vector2d uv = cam.project(p);
    kp.insert(kp.end(), {uv.x(), uv.y(), 1.0});
  }
  s.has_camera = true;
  s.camera = report::camera_view(cam, kp);
  s.tracks[0].rotations.assign(s.tracks[0].joints.size(), Quatd::identity());  // bone axes to draw
  write_text(page, report::viewer_html(s));
  const auto st = viewer_selftest(page);
  ASSERT_FALSE(st.is_null());
  EXPECT_EQ(st["inside_follow"], 150) << "the subject left the canvas while followed";
  EXPECT_EQ(st["inside_whole"], 150) << "the whole-path view does not frame the whole path";
  EXPECT_GT(st["size_ratio_follow"].get<double>(), 0.6) << "followed, the walker keeps its size: " << st.dump();
  EXPECT_LT(st["size_ratio_whole"].get<double>(), 0.8 * st["size_ratio_follow"].get<double>())
      << "the two modes are not different views: " << st.dump();
  EXPECT_GT(st["grid_pixels"].get<int>(), 100) << "no floor grid";
  EXPECT_EQ(st["timeline_bands"], 1);
  EXPECT_GT(st["mark_pixels"].get<int>(), 100) << "a gap frame is not marked in the picture";
  EXPECT_GT(st["camera_pixels"].get<int>(), 50) << "the camera inset shows no keypoints";
  EXPECT_GT(st["axes_pixels"].get<int>(), 20) << "no bone axes drawn";
  // Without marks, a camera or rotations, none shows.
  s.marks.clear();
  s.has_camera = false;
  s.tracks[0].rotations.clear();
  write_text(page, report::viewer_html(s));
  const auto plain = viewer_selftest(page);
  ASSERT_FALSE(plain.is_null());
  EXPECT_EQ(plain["mark_pixels"], 0);
  EXPECT_EQ(plain["camera_pixels"], 0);
  EXPECT_EQ(plain["timeline_bands"], 0);
  EXPECT_EQ(plain["axes_pixels"], 0);
  fs::remove_all(dir);
}

TEST(Viewer, DrawsASceneSurface) {
  NRMF_REQUIRE_CHROMIUM();
  const fs::path dir = scratch("viewer_scene");
  const fs::path page = dir / "view.html";
  report::Scene s = walk_scene(40);
  // A bench-sized box beside the walk, as a PROX grid's zero level.
  const SceneSdf box = sample_sdf(
      [](const Eigen::Vector3d& p) {
        const Eigen::Vector3d q = (p - Eigen::Vector3d(0.8, 0.2, 0.5)).cwiseAbs() - Eigen::Vector3d(0.3, 0.2, 0.6);
        return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
      },
      Eigen::Vector3d(-1, -0.5, -1), Eigen::Vector3d(2, 1.5, 2), 40);
  s.surface = scene_surface_points(box, 2000);
  ASSERT_GT(s.surface.size(), 500u);
  write_text(page, report::viewer_html(s));
  const auto st = viewer_selftest(page);
  ASSERT_FALSE(st.is_null());
  EXPECT_EQ(st["surface_points"], int(s.surface.size()));
  EXPECT_GT(st["surface_pixels"].get<int>(), 100) << "the scene's surface is not drawn";
  s.surface.clear();
  write_text(page, report::viewer_html(s));
  EXPECT_EQ(viewer_selftest(page)["surface_pixels"], 0);
  fs::remove_all(dir);
}
