// The demo report's index.html (host/report/demo_page.hpp).
#include "host/report/demo_page.hpp"

#include <cstdio>

#include "host/report/plots.hpp"

namespace nrmf::report {

namespace {

std::string f1(const nlohmann::json& v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v.get<double>());
  return b;
}

std::string row(const std::string& name, const nlohmann::json& e) {
  return "<tr><td>" + escape(name) + "</td><td>" + f1(e["mpjpe_mm"]) + "</td><td>" + f1(e["acc_error_m_s2"]) + "</td></tr>";
}

const char* kHead = "<tr><th></th><th>MPJPE (mm)</th><th>Acc error (m/s²)</th></tr>";

}  // namespace

std::string demo_page(const nlohmann::json& m) {
  const auto& d = m["denoise"];
  const auto& ib = m["inbetween"];
  const auto& f = m["fit2d"];
  std::string s =
      "<!doctype html><html><head><meta charset=\"utf-8\"><title>nrmf demo</title><style>"
      "body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em}td,th{padding:.2em 1em;border-bottom:1px solid #ddd;"
      "text-align:right}td:first-child{text-align:left}h2{margin-top:1.6em}img{max-width:100%}</style></head><body>"
      "<h1>nrmf demo</h1><p>Motion: " +
      escape(m["motion"]["source"].get<std::string>()) + ", " + std::to_string(m["motion"]["frames"].get<int>()) +
      " frames at 30 fps (<a href=\"motion.bvh\">motion.bvh</a>, "
      "<a href=\"joints.npy\">joints.npy</a>). The same unconditional prior serves every task below; only the data term changes. "
      "Total time " +
      f1(m["timings_s"]["total"]) + " s.</p>";
  s += "<h2>Denoising</h2><p>N(0, 4 cm) on every joint coordinate → <code>nrmf denoise</code>. "
       "<a href=\"view_denoise.html\">Open the viewer</a> · <a href=\"noisy.npy\">noisy.npy</a> · <a "
       "href=\"denoised.bvh\">denoised.bvh</a> · " +
       f1(d["seconds"]) + " s</p><table>" + kHead + row("noisy input", d["noisy"]) + row("denoised", d["denoised"]) +
       "</table><iframe src=\"view_denoise.html\" title=\"denoising viewer\" width=\"860\" height=\"780\" style=\"border:0\"></iframe>"
       "<p><img src=\"denoise_error.svg\" alt=\"error per frame\"></p><p><img src=\"denoise_joints.svg\" alt=\"error per joint\"></p>"
       "<p><img src=\"fields.svg\" alt=\"pose field over time\"></p>";
  s += "<h2>In-betweening</h2><p>Frames " + std::to_string(ib["gap"][0].get<int>()) + ".." + std::to_string(ib["gap"][1].get<int>() - 1) +
       " unknown → <code>nrmf inbetween</code>. <a href=\"view_inbetween.html\">Open the viewer</a> · <a "
       "href=\"inbetween.bvh\">inbetween.bvh</a> · " +
       f1(ib["seconds"]) + " s</p><table><tr><th></th><th>MPJPE in the gap (mm)</th></tr><tr><td>SLERP/LERP</td><td>" +
       f1(ib["slerp_gap_mpjpe_mm"]) + "</td></tr><tr><td>NRMF</td><td>" + f1(ib["nrmf_gap_mpjpe_mm"]) +
       "</td></tr></table><p><img src=\"inbetween_error.svg\" alt=\"gap error per frame\"></p>";
  s += "<h2>Monocular fitting</h2><p>2-D keypoints from a frontal camera (<a href=\"camera.json\">camera.json</a>, "
       "<a href=\"keypoints.npy\">keypoints.npy</a>; 2 px noise, 15 % dropped) and a jittery per-frame 3-D guess "
       "(<a href=\"init.npy\">init.npy</a>) → <code>nrmf fit2d</code>. <a href=\"view_fit2d.html\">Open the viewer</a> · "
       "<a href=\"fit2d.bvh\">fit2d.bvh</a> · " +
       f1(f["seconds"]) + " s</p><table>" + kHead + row("per-frame guess", f["init"]) + row("fitted", f["fitted"]) +
       "</table><p><img src=\"fit2d_error.svg\" alt=\"fit error per frame\"></p>";
  s += "<h2>Files</h2><p><a href=\"metrics.json\">metrics.json</a> holds every number above. Each task again by hand, from the "
       "folder <code>nrmf demo</code> ran in (the paths are relative to it):</p><pre>";
  for (const auto& c : m["reproduce"]) s += escape(c.get<std::string>()) + "\n";
  s += "</pre></body></html>\n";
  return s;
}

}  // namespace nrmf::report
