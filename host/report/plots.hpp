// SVG plots for reports: line plots over frames and bar charts per joint, as standalone
// SVG text that a browser shows inline or as a file, with no scripting and no fonts to fetch.
#pragma once

#include <string>
#include <vector>

namespace nrmf::report {

struct Series {
  std::string name, color;  // CSS colour
  std::vector<double> values;
};

// y over x = 0, 1, 2, ... (frames); non-finite values leave a gap.
std::string line_plot(const std::string& title, const std::string& x_label, const std::string& y_label, const std::vector<Series>& series,
                      int width = 640, int height = 260);

// One group of bars per label, one bar per series.
std::string bar_chart(const std::string& title, const std::string& y_label, const std::vector<std::string>& labels,
                      const std::vector<Series>& series, int width = 720, int height = 300);

// XML-escaped text.
std::string escape(const std::string& s);

}  // namespace nrmf::report
