// Plots next to the experiments' summaries: every numeric column of each
// results/<experiment>/metrics.csv as an SVG bar chart (methods as bars; grouped by gap, window
// length or mask where the table has one), listed in results/<experiment>/plots.md. Usage: build/plot_results [RESULTS_DIR]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <tuple>
#include <sstream>

#include "experiment_support.hpp"
#include "host/io/text_file.hpp"
#include "host/report/plots.hpp"
#include "kernels/error.hpp"

using namespace nrmf;
namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

bool numeric(const std::string& s, double& v) {
  char* end = nullptr;
  v = std::strtod(s.c_str(), &end);
  return !s.empty() && end == s.c_str() + s.size();
}

const char* kColours[] = {"#4e79a7", "#f28e2b", "#e15759", "#76b7b2", "#59a14f", "#edc948", "#b07aa1", "#ff9da7", "#9c755f", "#bab0ac"};

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string root = experiments::arg_or(argc, argv, 1, NRMF_SOURCE_DIR "/results");
    for (const auto& dir : fs::directory_iterator(root)) {
      const fs::path csv = dir.path() / "metrics.csv";
      if (!fs::exists(csv)) continue;
      std::stringstream in(io::read_file(csv.string()));
      std::string line;
      std::getline(in, line);
      const std::vector<std::string> head = split(line);
      const auto col = [&](const std::string& name) {
        for (size_t i = 0; i < head.size(); ++i)
          if (head[i] == name) return int(i);
        return -1;
      };
      // The experiments write method names as they are, some with commas: a row with more cells
      // than the header gives the extra ones back to its method.
      std::vector<std::vector<std::string>> rows;
      while (std::getline(in, line)) {
        if (line.empty()) continue;
        std::vector<std::string> r = split(line);
        const int m = col("method");
        while (m >= 0 && r.size() > head.size()) {
          r[size_t(m)] += "," + r[size_t(m) + 1];
          r.erase(r.begin() + m + 1);
        }
        rows.push_back(r);
      }
      // Tables with several protocols group the bars by them: in-betweening by gap, denoising by
      // window length, partial observations by mask.
      int gap = -1;
      std::string group_prefix, group_suffix;
      for (const auto& [name, prefix, suffix] :
           {std::tuple<const char*, const char*, const char*>{"gap", "gap ", ""}, {"frames", "", " frames"}, {"mask", "", ""}})
        if (gap < 0 && col(name) >= 0) gap = col(name), group_prefix = prefix, group_suffix = suffix;
      const int method = col("method");
      if (method < 0) continue;
      std::string md = "# Plots of `" + dir.path().filename().string() +
                       "/metrics.csv`\n\nWritten by `build/plot_results` from the table " + "the experiment wrote.\n\n";
      for (size_t c = 0; c < head.size(); ++c) {
        if (int(c) == method || int(c) == gap || head[c] == "seconds") continue;
        std::vector<std::string> labels, methods;
        std::map<std::string, std::map<std::string, double>> value;  // method -> label -> v
        bool ok = true;
        for (const auto& r : rows) {
          double v;
          if (r.size() != head.size() || !numeric(r[c], v)) {
            ok = false;
            break;
          }
          const std::string label = gap >= 0 ? group_prefix + r[size_t(gap)] + group_suffix : r[size_t(method)];
          if (std::find(labels.begin(), labels.end(), label) == labels.end()) labels.push_back(label);
          if (std::find(methods.begin(), methods.end(), r[size_t(method)]) == methods.end()) methods.push_back(r[size_t(method)]);
          value[r[size_t(method)]][label] = v;
        }
        if (!ok || rows.empty()) continue;
        std::vector<report::Series> series;
        if (gap >= 0) {
          for (size_t m = 0; m < methods.size(); ++m) {
            report::Series s{methods[m], kColours[m % 10], {}};
            for (const auto& l : labels) s.values.push_back(value[methods[m]].count(l) ? value[methods[m]][l] : NAN);
            series.push_back(s);
          }
        } else {
          report::Series s{head[c], kColours[0], {}};
          for (const auto& l : labels) s.values.push_back(value[l][l]);
          series.push_back(s);
        }
        const std::string name = head[c] + ".svg";
        io::write_file_atomic((dir.path() / name).string(),
                              report::bar_chart(dir.path().filename().string() + ": " + head[c], head[c], labels, series));
        md += "![" + head[c] + "](" + name + ")\n\n";
      }
      io::write_file_atomic((dir.path() / "plots.md").string(), md);
      std::fprintf(stderr, "plot_results: %s\n", dir.path().c_str());
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plot_results: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
