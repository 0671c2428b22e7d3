// `nrmf bench` (issue 42, docs/performance.md): every backend's throughput on one of a model's
// field networks, a table on the terminal and --json, parity checked on every run (exit 1 when a
// backend differs from the CPU reference by more than --tolerance).
#include <omp.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "host/cli/cli.hpp"
#include "host/cli/progress.hpp"
#include "host/io/text_file.hpp"
#include "host/model/backend_bench.hpp"
#include "host/model/model.hpp"
#include "kernels/error.hpp"
#include "kernels/mlp/evaluator_dispatch.hpp"
#include "kernels/vulkan/evaluator_vulkan.hpp"

namespace nrmf::cli {

namespace {

struct BenchArgs {
  std::string field = "pose", json;
  std::vector<int> batches = BenchOptions().batches;
  std::vector<std::string> backends = {"reference", "eigen", "cpu", "vulkan"};
  std::vector<std::string> ops = {"values", "gradients", "projection"};
  double min_time = BenchOptions().min_seconds, cell_budget = BenchOptions().cell_budget, tolerance = BenchOptions().tolerance,
         projection_tolerance = BenchOptions().projection_tolerance;
  std::string staging = "auto";
};

std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown CPU";
}

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const auto& x : v) s += (s.empty() ? "" : ",") + x;
  return s;
}

// Microseconds, or "-" for a time that was not measured.
std::string micros(double s) {
  if (s < 0) return "-";
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", s * 1e6);
  return b;
}

void print_table(const BenchReport& r, const std::vector<BenchBackend>& backends) {
  std::printf("\n%-10s %-6s %-10s %7s %6s %13s %12s %8s %13s %13s  %s\n", "op", "batch", "backend", "", "calls", "wall us/call", "items/s",
              "x cpu", "GPU us/call", "dispatch us", "parity");
  std::vector<const BenchCell*> order;
  for (const auto& c : r.cells) order.push_back(&c);
  auto rank = [&](const BenchCell* c) {
    for (size_t i = 0; i < backends.size(); ++i)
      if (backends[i].name == c->backend) return int(i);
    return 0;
  };
  std::stable_sort(order.begin(), order.end(), [&](const BenchCell* a, const BenchCell* b) {
    if (a->op != b->op) return a->op < b->op;
    if (a->batch != b->batch) return a->batch < b->batch;
    return rank(a) < rank(b);
  });
  BenchOp last_op = BenchOp::Values;
  bool first = true;
  for (const BenchCell* c : order) {
    if (!first && c->op != last_op) std::printf("\n");
    first = false, last_op = c->op;
    if (!c->skipped.empty()) {
      std::printf("%-10s %-6d %-10s %7s %s\n", bench_op_name(c->op), c->batch, c->backend.c_str(), "", ("not run: " + c->skipped).c_str());
      continue;
    }
    char ratio[16] = "-";
    if (c->ratio_to_cpu > 0) std::snprintf(ratio, sizeof ratio, "%.2f", c->ratio_to_cpu);
    std::printf("%-10s %-6d %-10s %7s %6d %13s %12.4g %8s %13s %13s  %.1e %s\n", bench_op_name(c->op), c->batch, c->backend.c_str(), "",
                c->calls, micros(c->wall_s).c_str(), c->items_per_s, ratio, micros(c->device_s).c_str(), micros(c->compute_s).c_str(),
                c->parity, c->parity_ok ? "ok" : "FAILED");
  }
}

void run_bench_command(const BenchArgs& a, const CommonOptions& o, const std::string& cmdline) {
  apply_common_options(o);
  if (!a.json.empty()) require_output("--json", a.json, ".json");
  if (a.batches.empty()) throw Error("--batches needs at least one batch size");
  for (int b : a.batches)
    if (b < 1 || b > (1 << 22)) throw Error("--batches: " + std::to_string(b) + " is not a batch size from 1 to 4194304");
  if (!(a.min_time >= 0) || !(a.cell_budget > 0) || !(a.tolerance > 0) || !(a.projection_tolerance > 0))
    throw Error("--min-time, --cell-budget, --tolerance and --projection-tolerance must be positive");
  const Model model = load_model_option(o);
  const std::string model_path = o.model.empty() ? shipped_model_path() : o.model;
  BenchOptions bo;
  bo.batches = a.batches;
  bo.min_seconds = a.min_time, bo.cell_budget = a.cell_budget, bo.tolerance = a.tolerance, bo.projection_tolerance = a.projection_tolerance,
  bo.seed = o.seed ? o.seed : 1;
  bo.ops.clear();
  for (const auto& op : a.ops)
    bo.ops.push_back(op == "values" ? BenchOp::Values : op == "gradients" ? BenchOp::Gradients : BenchOp::Projection);
  const mlp::FieldNet* net = nullptr;
  if (a.field == "trajectory") {
    if (model.trajectory.empty()) throw Error(model_path + " has no trajectory field (nrmf train --trajectory-steps N makes one)");
    net = &model.trajectory.net;
    bo.projectable = false;
  } else {
    bo.kind = a.field == "pose" ? FieldKind::Pose : a.field == "velocity" ? FieldKind::Velocity : FieldKind::Acceleration;
    net = &model.field(bo.kind);
  }

  std::vector<BenchBackend> backends;
  auto wanted = [&](const std::string& b) { return std::find(a.backends.begin(), a.backends.end(), b) != a.backends.end(); };
  if (wanted("reference"))
    backends.push_back({"reference", "CPU, plain loops, double sums", [net] { return mlp::make_reference_evaluator(*net); }});
  if (wanted("eigen")) backends.push_back({"eigen", "CPU, Eigen products", [net] { return mlp::make_eigen_evaluator(*net); }});
  // The fast path is the ratios' denominator: it runs whenever anything is compared with it.
  backends.push_back({"cpu", std::string("CPU, register-tiled ") + mlp::tiled_kernel_isa() + " (the fast path)",
                      [net] { return mlp::make_fast_evaluator(*net); }});
  std::vector<std::unique_ptr<vk::Context>> contexts;
  nlohmann::json devices = nlohmann::json::array();
  std::string vulkan_note;
  if (wanted("vulkan")) {
    try {
      for (const auto& d : vk::list_devices()) {
        if (!o.vk_device.empty() && o.vk_device != std::to_string(d.index) && d.name.find(o.vk_device) == std::string::npos) continue;
        vk::ContextOptions co;
        co.device = std::to_string(d.index);
        co.quiet = true;
        co.staging = a.staging == "on" ? vk::Staging::On : a.staging == "off" ? vk::Staging::Off : vk::Staging::Auto;
        contexts.push_back(std::make_unique<vk::Context>(co));
        const vk::DeviceInfo& info = contexts.back()->device_info();
        vk::Context* ctx = contexts.back().get();
        const FieldKind kind = bo.kind;
        const std::string name = "vulkan:" + std::to_string(d.index);
        std::string desc = info.name + " [" + info.type + (info.type == "cpu" ? ": a CPU implementation, not a GPU" : "") + "], " +
                           (info.staging ? "device-local buffers, staging copies" : "mapped memory") + ", subgroup " +
                           std::to_string(info.subgroup_size);
        backends.push_back({name, desc, [net, ctx, kind] { return vk::make_vulkan_evaluator(*net, *ctx, kind); }});
        devices.push_back({{"backend", name},
                           {"name", info.name},
                           {"type", info.type},
                           {"driver", info.driver},
                           {"api", info.api_string()},
                           {"staging", info.staging},
                           {"subgroup_size", info.subgroup_size},
                           {"device_local_bytes", info.device_local_bytes},
                           {"timestamps", ctx->timestamps_supported()}});
      }
      if (devices.empty()) vulkan_note = o.vk_device.empty() ? "no Vulkan devices" : "no Vulkan device matches --vk-device " + o.vk_device;
    } catch (const Error& e) {
      vulkan_note = e.what();
    }
  }

  std::printf("nrmf bench: the %s field of %s (%zu parameters, %d inputs)\n", a.field.c_str(), model_path.c_str(), net->param_count(),
              net->spec.input_size());
  std::printf("command: %s\ncpu: %s, %d threads\n", cmdline.c_str(), cpu_model().c_str(), omp_get_max_threads());
  for (const auto& b : backends) std::printf("  %-10s %s\n", b.name.c_str(), b.device.c_str());
  if (!vulkan_note.empty()) std::printf("  %-10s not measured: %s\n", "vulkan", vulkan_note.c_str());
  std::fflush(stdout);

  const size_t ops = bo.projectable
                         ? bo.ops.size()
                         : size_t(std::count_if(bo.ops.begin(), bo.ops.end(), [](BenchOp op) { return op != BenchOp::Projection; }));
  Progress progress("bench", int(backends.size() * ops * bo.batches.size()), "cells");
  const BenchReport rep = run_bench(*net, backends, bo, [&](int done, int) { progress.update(done); });
  progress.finish();
  print_table(rep, backends);
  std::printf("\n%zu cells in %.1f s; parity against the CPU reference %s (tolerance %.0e, projection end points %.0e)\n", rep.cells.size(),
              rep.seconds, rep.parity_ok ? "holds everywhere" : "FAILED", bo.tolerance, bo.projection_tolerance);

  if (!a.json.empty()) {
    nlohmann::json cells = nlohmann::json::array();
    for (const auto& c : rep.cells) {
      nlohmann::json j = {{"backend", c.backend}, {"op", bench_op_name(c.op)}, {"batch", c.batch}};
      if (!c.skipped.empty()) {
        j["skipped"] = c.skipped;
      } else {
        j.update({{"calls", c.calls},
                  {"wall_s", c.wall_s},
                  {"items_per_s", c.items_per_s},
                  {"ratio_to_cpu", c.ratio_to_cpu},
                  {"parity", c.parity},
                  {"parity_rows", c.parity_rows},
                  {"parity_ok", c.parity_ok}});
        if (c.device_s >= 0) j.update({{"device_s", c.device_s}, {"dispatch_s", c.compute_s}});
      }
      cells.push_back(j);
    }
    nlohmann::json backends_json = nlohmann::json::array();
    for (const auto& b : backends) backends_json.push_back({{"name", b.name}, {"device", b.device}});
    const nlohmann::json doc = {{"command", cmdline},
                                {"version", NRMF_VERSION},
                                {"model", model_path},
                                {"field", a.field},
                                {"parameters", net->param_count()},
                                {"inputs", net->spec.input_size()},
                                {"cpu", cpu_model()},
                                {"threads", omp_get_max_threads()},
                                {"cpu_kernel", mlp::tiled_kernel_isa()},
                                {"backends", backends_json},
                                {"vulkan_devices", devices},
                                {"vulkan_note", vulkan_note},
                                {"tolerance", bo.tolerance},
                                {"projection_tolerance", bo.projection_tolerance},
                                {"min_time_s", bo.min_seconds},
                                {"cell_budget_s", bo.cell_budget},
                                {"seed", bo.seed},
                                {"parity_ok", rep.parity_ok},
                                {"seconds", rep.seconds},
                                {"cells", cells}};
    io::write_file_atomic(a.json, doc.dump(2) + "\n");
  }
  std::fflush(stdout);
  if (!rep.parity_ok) {
    for (const auto& c : rep.cells)
      if (c.skipped.empty() && !c.parity_ok) {
        char b[256];
        std::snprintf(b, sizeof b, "parity: %s %s at batch %d differs from the CPU reference by %.2e (tolerance %.0e)", c.backend.c_str(),
                      bench_op_name(c.op), c.batch, c.parity, c.op == BenchOp::Projection ? bo.projection_tolerance : bo.tolerance);
        throw Error(b);
      }
  }
}

}  // namespace

void register_bench(CLI::App& app, CommonOptions& o) {
  CLI::App* c = app.add_subcommand("bench", "Compare the backends' throughput on a field network, with parity checks");
  auto a = std::make_shared<BenchArgs>();
  c->add_option("--model", o.model, "Model file (default: the shipped model)");
  c->add_option("--threads", o.threads, "CPU threads (0: all cores)")->check(CLI::NonNegativeNumber);
  c->add_option("--seed", o.seed, "Seed of the random inputs");
  c->add_option("--vk-device", o.vk_device, "Only this Vulkan device (index or name; default: every device)");
  c->add_option("--field", a->field, "Which network")
      ->check(CLI::IsMember({"pose", "velocity", "acceleration", "trajectory"}))
      ->capture_default_str();
  c->add_option("--batches", a->batches, "Batch sizes")->delimiter(',')->capture_default_str();
  c->add_option("--backends", a->backends, "Backends to measure (cpu always runs: the ratios are to it)")
      ->delimiter(',')
      ->check(CLI::IsMember({"reference", "eigen", "cpu", "vulkan"}))
      ->capture_default_str();
  c->add_option("--ops", a->ops, "What to time")
      ->delimiter(',')
      ->check(CLI::IsMember({"values", "gradients", "projection"}))
      ->capture_default_str();
  c->add_option("--min-time", a->min_time, "Seconds of timed calls per cell, at least one call")->capture_default_str();
  c->add_option("--cell-budget", a->cell_budget, "Seconds a call may be predicted to take before its cell is left out")
      ->capture_default_str();
  c->add_option("--tolerance", a->tolerance, "Largest relative difference of values and gradients from the CPU reference")
      ->capture_default_str();
  c->add_option("--projection-tolerance", a->projection_tolerance,
                "Largest distance of a projection's end point from the reference's, as a share of the way it moved")
      ->capture_default_str();
  c->add_option("--staging", a->staging, "Vulkan buffers: auto (staging on discrete GPUs), on, off")
      ->check(CLI::IsMember({"auto", "on", "off"}))
      ->capture_default_str();
  c->add_option("--json", a->json, "Write every cell as JSON");
  c->callback([a, &o, c] {
    std::string cmd = "nrmf bench --field " + a->field + " --batches ";
    for (size_t i = 0; i < a->batches.size(); ++i) cmd += (i ? "," : "") + std::to_string(a->batches[i]);
    cmd += " --backends " + join(a->backends) + " --ops " + join(a->ops);
    for (const char* flag : {"--model", "--threads", "--seed", "--vk-device", "--min-time", "--cell-budget", "--tolerance",
                             "--projection-tolerance", "--staging", "--json"})
      if (c->count(flag)) cmd += std::string(" ") + flag + " " + c->get_option(flag)->as<std::string>();
    run_bench_command(*a, o, cmd);
  });
}

}  // namespace nrmf::cli
