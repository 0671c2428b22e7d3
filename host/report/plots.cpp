// SVG line plots and bar charts (host/report/plots.hpp): linear axes with "nice" ticks.
#include "host/report/plots.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace nrmf::report {

namespace {

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

std::string px(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.1f", v);
  return b;
}

// Ticks at 1, 2 or 5 times a power of ten covering [lo, hi].
std::vector<double> ticks(double lo, double hi) {
  const double span = std::max(hi - lo, 1e-12);
  const double raw = span / 5, p = std::pow(10.0, std::floor(std::log10(raw)));
  const double step = raw / p < 1.5 ? p : raw / p < 3.5 ? 2 * p : raw / p < 7.5 ? 5 * p : 10 * p;
  std::vector<double> t;
  for (double v = std::ceil(lo / step) * step; v <= hi + 1e-9 * span; v += step) t.push_back(std::abs(v) < 1e-12 * step ? 0.0 : v);
  return t;
}

struct Frame {
  double x0, y0, x1, y1;  // plot area in pixels
  double lo, hi;          // y range
  double map_y(double v) const { return y1 - (v - lo) / (hi - lo) * (y1 - y0); }
};

std::string open_svg(int w, int h, const std::string& title) {
  return "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" + std::to_string(w) + "\" height=\"" + std::to_string(h) +
         "\" viewBox=\"0 0 " + std::to_string(w) + " " + std::to_string(h) +
         "\" font-family=\"sans-serif\" font-size=\"11\"><rect width=\"100%\" height=\"100%\" fill=\"white\"/>"
         "<text x=\"" +
         std::to_string(w / 2) + "\" y=\"16\" text-anchor=\"middle\" font-size=\"13\">" + escape(title) + "</text>";
}

std::string y_axis(const Frame& f, const std::string& label) {
  std::string s;
  for (double t : ticks(f.lo, f.hi)) {
    const std::string y = px(f.map_y(t));
    s += "<line x1=\"" + px(f.x0) + "\" x2=\"" + px(f.x1) + "\" y1=\"" + y + "\" y2=\"" + y + "\" stroke=\"#e4e4e4\"/>";
    s += "<text x=\"" + px(f.x0 - 4) + "\" y=\"" + y + "\" dy=\"4\" text-anchor=\"end\">" + num(t) + "</text>";
  }
  s += "<text transform=\"translate(12," + px((f.y0 + f.y1) / 2) + ") rotate(-90)\" text-anchor=\"middle\">" + escape(label) + "</text>";
  s += "<rect x=\"" + px(f.x0) + "\" y=\"" + px(f.y0) + "\" width=\"" + px(f.x1 - f.x0) + "\" height=\"" + px(f.y1 - f.y0) +
       "\" fill=\"none\" stroke=\"#999\"/>";
  return s;
}

// Legend entries left to right from (x0, y), wrapped at x1 into rows 16 px apart.
std::string legend(const std::vector<Series>& series, double x0, double x1, double y) {
  std::string s;
  double x = x0;
  for (const auto& se : series) {
    const double w = 24 + 6.5 * double(se.name.size());
    if (x > x0 && x + w > x1) x = x0, y += 16;
    s += "<rect x=\"" + px(x) + "\" y=\"" + px(y - 8) + "\" width=\"10\" height=\"10\" fill=\"" + se.color + "\"/>";
    s += "<text x=\"" + px(x + 14) + "\" y=\"" + px(y + 1) + "\">" + escape(se.name) + "</text>";
    x += w;
  }
  return s;
}

// Extra height the wrapped legend needs beyond its first row.
int legend_extra(const std::vector<Series>& series, double x0, double x1) {
  double x = x0;
  int rows = 1;
  for (const auto& se : series) {
    const double w = 24 + 6.5 * double(se.name.size());
    if (x > x0 && x + w > x1) x = x0, ++rows;
    x += w;
  }
  return 16 * (rows - 1);
}

void range(const std::vector<Series>& series, double& lo, double& hi) {
  lo = 0, hi = 0;
  bool any = false;
  for (const auto& se : series)
    for (double v : se.values)
      if (std::isfinite(v)) {
        lo = any ? std::min(lo, v) : std::min(0.0, v);
        hi = any ? std::max(hi, v) : v;
        any = true;
      }
  if (hi <= lo) hi = lo + 1;
  hi += 0.05 * (hi - lo);
}

}  // namespace

std::string escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

std::string line_plot(const std::string& title, const std::string& x_label, const std::string& y_label, const std::vector<Series>& series,
                      int width, int height) {
  Frame f{56, 28, double(width) - 12, double(height) - 46, 0, 1};
  range(series, f.lo, f.hi);
  size_t n = 1;
  for (const auto& se : series) n = std::max(n, se.values.size());
  auto map_x = [&](double i) { return f.x0 + i / double(std::max<size_t>(n - 1, 1)) * (f.x1 - f.x0); };
  std::string s = open_svg(width, height + legend_extra(series, f.x0, f.x1), title) + y_axis(f, y_label);
  for (double t : ticks(0, double(n - 1)))
    s += "<text x=\"" + px(map_x(t)) + "\" y=\"" + px(f.y1 + 14) + "\" text-anchor=\"middle\">" + num(t) + "</text>";
  s += "<text x=\"" + px((f.x0 + f.x1) / 2) + "\" y=\"" + px(f.y1 + 28) + "\" text-anchor=\"middle\">" + escape(x_label) + "</text>";
  for (const auto& se : series) {
    std::string d;
    bool pen = false;
    for (size_t i = 0; i < se.values.size(); ++i) {
      if (!std::isfinite(se.values[i])) {
        pen = false;
        continue;
      }
      d += pen ? 'L' : 'M';
      d += px(map_x(double(i)));
      d += ',';
      d += px(f.map_y(se.values[i]));
      pen = true;
    }
    if (!d.empty()) s += "<path d=\"" + d + "\" fill=\"none\" stroke=\"" + se.color + "\" stroke-width=\"1.5\"/>";
  }
  return s + legend(series, f.x0, f.x1, double(height) - 6) + "</svg>\n";
}

std::string bar_chart(const std::string& title, const std::string& y_label, const std::vector<std::string>& labels,
                      const std::vector<Series>& series, int width, int height) {
  Frame f{56, 28, double(width) - 12, double(height) - 86, 0, 1};
  range(series, f.lo, f.hi);
  std::string s = open_svg(width, height + legend_extra(series, f.x0, f.x1), title) + y_axis(f, y_label);
  const double group = (f.x1 - f.x0) / double(std::max<size_t>(labels.size(), 1));
  const double bar = group * 0.8 / double(std::max<size_t>(series.size(), 1));
  for (size_t i = 0; i < labels.size(); ++i) {
    const double gx = f.x0 + group * double(i) + group * 0.1;
    for (size_t k = 0; k < series.size(); ++k) {
      const double v = i < series[k].values.size() ? series[k].values[i] : NAN;
      if (!std::isfinite(v)) continue;
      const double y = f.map_y(std::max(v, f.lo)), y0 = f.map_y(std::max(0.0, f.lo));
      s += "<rect x=\"" + px(gx + bar * double(k)) + "\" y=\"" + px(std::min(y, y0)) + "\" width=\"" + px(bar * 0.95) + "\" height=\"" +
           px(std::abs(y0 - y)) + "\" fill=\"" + series[k].color + "\"><title>" + escape(labels[i]) + " " + escape(series[k].name) + ": " +
           num(v) + "</title></rect>";
    }
    const double cx = gx + group * 0.4;
    s += "<text transform=\"translate(" + px(cx) + "," + px(f.y1 + 6) + ") rotate(60)\" font-size=\"10\">" + escape(labels[i]) + "</text>";
  }
  return s + legend(series, f.x0, f.x1, double(height) - 6) + "</svg>\n";
}

}  // namespace nrmf::report
