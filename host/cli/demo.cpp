// `nrmf demo`: the README's main job. At this stage of the project it exercises the foundation
// end to end (make or import a motion, canonical BVH/NPY round trip, states and re-integration)
// and writes a report folder; field-based tasks join it as they land (DESIGN §4).
#include <chrono>
#include <cstdio>
#include <filesystem>

#include <random>

#include "host/cli/cli.hpp"
#include "host/fields/scoring.hpp"
#include "host/tto/denoise.hpp"
#include "host/import/import.hpp"
#include "host/io/text_file.hpp"
#include "host/motion/states.hpp"
#include "host/motion/synthetic.hpp"
#include "kernels/error.hpp"

namespace nrmf::cli {

namespace {

struct DemoArgs {
  std::string in, out = "nrmf-demo";
  int frames = 150;
};

double mean(const std::vector<float>& v) {
  double s = 0;
  for (float x : v) s += x;
  return v.empty() ? 0.0 : s / double(v.size());
}

// The motion with every non-root joint turned by a random 0.3 rad (mean per joint): implausible.
Motion corrupted(const Motion& m, uint64_t seed) {
  Motion c = m;
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0, 1);
  for (int t = 0; t < c.frames; ++t)
    for (int j = 1; j < c.joints(); ++j)
      c.rotation(t, j) = so3::canonical_hemisphere(
          so3::plus(c.rotation(t, j), Eigen::Vector3d(Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized() * 0.3)));
  return c;
}

double max_position_error(const std::vector<Eigen::Vector3d>& a, const std::vector<Eigen::Vector3d>& b) {
  double e = 0;
  for (size_t i = 0; i < a.size() && i < b.size(); ++i) e = std::max(e, (a[i] - b[i]).norm());
  return e;
}

std::string html_report(const nlohmann::json& m) {
  std::string rows;
  for (auto it = m["checks"].begin(); it != m["checks"].end(); ++it)
    rows += "<tr><td>" + it.key() + "</td><td>" + it.value().dump() + "</td></tr>\n";
  return "<!doctype html><html><head><meta charset=\"utf-8\"><title>nrmf demo</title>"
         "<style>body{font-family:sans-serif;max-width:50em;margin:2em auto}td{padding:.2em 1em;border-bottom:1px solid #ddd}</style>"
         "</head><body><h1>nrmf demo</h1><p>Motion: " + m["motion"]["source"].get<std::string>() + ", " +
         std::to_string(m["motion"]["frames"].get<int>()) +
         " frames at 30 fps.</p><p>Files: <a href=\"motion.bvh\">motion.bvh</a> (canonical BVH), "
         "<a href=\"joints.npy\">joints.npy</a> (T,22,3), <a href=\"metrics.json\">metrics.json</a>.</p>"
         "<h2>Checks</h2><table>" + rows + "</table>" +
         (m["fields"].is_null() ? std::string() : "<h2>Field values (mean over frames)</h2><pre>" + m["fields"].dump(2) + "</pre>") +
         (m["denoise"].is_null() ? std::string()
                                 : "<h2>Denoising</h2><p><a href=\"denoised.bvh\">denoised.bvh</a></p><pre>" + m["denoise"].dump(2) + "</pre>") +
         "<p>In-betweening, monocular fitting and generation join this report as they land.</p>"
         "</body></html>\n";
}

void run_demo(const DemoArgs& a, const CommonOptions& o) {
  apply_common_options(o);
  const auto t0 = std::chrono::steady_clock::now();
  Motion m;
  std::string source;
  if (a.in.empty()) {
    if (a.frames < 3) throw Error("--frames must be at least 3");
    m = synthetic_walk(a.frames);
    source = "synthetic walk";
  } else {
    m = import_file(a.in).motion;
    source = a.in;
  }
  std::error_code ec;
  std::filesystem::create_directories(a.out, ec);
  if (ec) throw Error("cannot create report folder '" + a.out + "': " + ec.message());

  const std::string bvh_path = a.out + "/motion.bvh";
  bvh::write(to_bvh(m), bvh_path);
  npy::write(positions_array(m), a.out + "/joints.npy");
  // Round trip through the canonical BVH: what a user's viewer or pipeline would see.
  const Motion back = import_file(bvh_path).motion;
  const double bvh_err = max_position_error(m.joint_positions(), back.joint_positions());
  const MotionStates st = compute_states(m);
  const auto theta = integrate_states(st.theta.data(), st.omega.data(), st.acc.data(), st.frames - 1, st.joints, st.fps);
  double int_err = 0;
  for (size_t i = 0; i < theta.size(); ++i) int_err = std::max(int_err, so3::geodesic_distance(theta[i], st.theta[i]));
  nlohmann::json fields = nullptr, denoise = nullptr;
  const std::string model_path = o.model.empty() ? shipped_model_path() : o.model;
  if (std::filesystem::exists(model_path, ec)) {
    const Model model = load_model(model_path);
    const FrameScores clean = score_motion(model, m, &mlp::make_fast_evaluator);
    const FrameScores noisy = score_motion(model, corrupted(m, o.seed), &mlp::make_fast_evaluator);
    // Denoising: the motion's joints with N(0, 4 cm) on every coordinate, cleaned by the prior.
    std::vector<Eigen::Vector3d> gt = m.joint_positions(), jittered = gt;
    std::mt19937_64 rng(o.seed + 1);
    std::normal_distribution<double> n4(0, 0.04);
    for (auto& p : jittered) p += Eigen::Vector3d(n4(rng), n4(rng), n4(rng));
    const tto::DenoiseResult den = tto::denoise(model, jittered, m.frames, tto::DenoiseOptions{});
    bvh::write(to_bvh(den.motion), a.out + "/denoised.bvh");
    auto mpjpe = [&](const std::vector<Eigen::Vector3d>& x) {
      double e = 0;
      for (size_t i = 0; i < x.size(); ++i) e += (x[i] - gt[i]).norm();
      return 1000 * e / double(x.size());
    };
    denoise = {{"noise_m", 0.04},
               {"mpjpe_noisy_mm", mpjpe(jittered)},
               {"mpjpe_denoised_mm", mpjpe(den.joints)},
               {"seconds", den.seconds_init + den.seconds_stage1 + den.seconds_stage2}};
    fields = {{"model", model_path},
              {"clean_mean", {{"pose", mean(clean.pose)}, {"velocity", mean(clean.velocity)}, {"acceleration", mean(clean.acceleration)}}},
              {"corrupted_0.3rad_mean",
               {{"pose", mean(noisy.pose)}, {"velocity", mean(noisy.velocity)}, {"acceleration", mean(noisy.acceleration)}}}};
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  nlohmann::json metrics = {
      {"fields", fields},
      {"denoise", denoise},
      {"command", "demo"},
      {"motion", {{"source", source}, {"frames", m.frames}, {"fps", m.fps}}},
      {"checks",
       {{"bvh_round_trip_max_joint_error_m", bvh_err},
        {"state_reintegration_max_half_angle_rad", int_err},
        {"states", {{"theta", st.frames}, {"omega", st.frames - 1}, {"acc", st.frames - 2}}}}},
      {"timings_s", {{"total", seconds}}}};
  io::write_file_atomic(a.out + "/metrics.json", metrics.dump(2) + "\n");
  io::write_file_atomic(a.out + "/index.html", html_report(metrics));
  write_metrics(o, metrics);
  std::printf("nrmf demo: %s, %d frames; BVH round trip max error %.2e m; re-integration error %.2e rad\n", source.c_str(),
              m.frames, bvh_err, int_err);
  if (!fields.is_null())
    std::printf("nrmf demo: field values, clean vs corrupted (0.3 rad per joint): pose %.4f vs %.4f, velocity %.4f vs %.4f, "
                "acceleration %.4f vs %.4f\n",
                fields["clean_mean"]["pose"].get<double>(), fields["corrupted_0.3rad_mean"]["pose"].get<double>(),
                fields["clean_mean"]["velocity"].get<double>(), fields["corrupted_0.3rad_mean"]["velocity"].get<double>(),
                fields["clean_mean"]["acceleration"].get<double>(), fields["corrupted_0.3rad_mean"]["acceleration"].get<double>());
  if (!denoise.is_null())
    std::printf("nrmf demo: denoising (4 cm noise): MPJPE %.1f mm -> %.1f mm in %.2f s (denoised.bvh)\n",
                denoise["mpjpe_noisy_mm"].get<double>(), denoise["mpjpe_denoised_mm"].get<double>(), denoise["seconds"].get<double>());
  std::printf("nrmf demo: report written to %s/index.html (%.2f s)\n", a.out.c_str(), seconds);
}

}  // namespace

void register_demo(CLI::App& app, CommonOptions& o) {
  auto a = std::make_shared<DemoArgs>();
  CLI::App* c = app.add_subcommand("demo", "Run the main job on a motion it makes itself (or --in FILE.bvh) and write a report folder");
  c->add_option("--in", a->in, "Use this BVH instead of the built-in synthetic walk");
  c->add_option("--out", a->out, "Report folder")->capture_default_str();
  c->add_option("--frames", a->frames, "Frames of the synthetic walk")->capture_default_str();
  add_common_options(c, o);
  c->callback([a, &o] { run_demo(*a, o); });
}

}  // namespace nrmf::cli
