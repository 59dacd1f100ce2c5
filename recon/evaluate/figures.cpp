#include "recon/evaluate/figures.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "common/svg.h"

namespace pm::eval {

namespace {

// The paper's Fig. 6 colours: bladder blue, rectum orange, uterus green; then the tab10 palette.
const char* organ_colour(const std::string& organ, int index) {
  if (organ == "bladder") return "#1f77b4";
  if (organ == "rectum") return "#ff7f0e";
  if (organ == "uterus") return "#2ca02c";
  static const char* others[] = {"#d62728", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return others[index % 7];
}

const char* method_colour(int index) {
  static const char* palette[] = {"#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd",
                                  "#8c564b", "#e377c2", "#7f7f7f", "#bcbd22", "#17becf"};
  return palette[index % 10];
}

std::string tick_label(double v, double step) {
  char b[32];
  const int decimals = std::max(0, static_cast<int>(std::ceil(-std::log10(step) - 1e-9)));
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

// A plot area [left, right] x [top, bottom] mapping data [x0, x1] x [y0, y1].
struct Frame {
  double left, right, top, bottom, x0, x1, y0, y1;
  double x(double v) const { return left + (v - x0) / (x1 - x0) * (right - left); }
  double y(double v) const { return bottom - (v - y0) / (y1 - y0) * (bottom - top); }
};

void axes(Svg& svg, const Frame& f, const std::string& xlabel, const std::string& ylabel, bool x_ticks) {
  const SvgStyle axis = stroke_style("black");
  const SvgStyle grid = stroke_style("#dddddd");
  const std::vector<double> yt = nice_ticks(f.y0, f.y1);
  const double ystep = yt.size() > 1 ? yt[1] - yt[0] : f.y1 - f.y0;
  for (double v : yt) {
    svg.line(f.left, f.y(v), f.right, f.y(v), grid);
    svg.text(f.left - 6, f.y(v) + 4, tick_label(v, ystep), text_style(11, TextAnchor::end));
  }
  if (x_ticks) {
    const std::vector<double> xt = nice_ticks(f.x0, f.x1);
    const double xstep = xt.size() > 1 ? xt[1] - xt[0] : f.x1 - f.x0;
    for (double v : xt) {
      svg.line(f.x(v), f.bottom, f.x(v), f.bottom + 5, axis);
      svg.text(f.x(v), f.bottom + 18, tick_label(v, xstep), text_style(11, TextAnchor::middle));
    }
  }
  svg.line(f.left, f.bottom, f.right, f.bottom, axis);
  svg.line(f.left, f.top, f.left, f.bottom, axis);
  svg.text((f.left + f.right) / 2, f.bottom + 40, xlabel, text_style(12, TextAnchor::middle));
  svg.text(f.left - 48, (f.top + f.bottom) / 2, ylabel, text_style(12, TextAnchor::middle, -90));
}

double quantile(const std::vector<double>& sorted, double q) {
  const double pos = q * static_cast<double>(sorted.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (pos - static_cast<double>(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace

std::vector<double> nice_ticks(double lo, double hi, int target) {
  std::vector<double> ticks;
  if (!(hi > lo) || target < 1) return ticks;
  const double raw = (hi - lo) / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * magnitude >= raw * 0.99) {
      step = m * magnitude;
      break;
    }
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step)
    ticks.push_back(std::fabs(v) < step * 1e-9 ? 0.0 : v);
  return ticks;
}

std::string convergence_figure(const Aggregates& a, bool dsc) {
  struct Series {
    std::string organ;
    bool hot;
    std::vector<double> x, mean, low, high;
  };
  std::vector<Series> series;
  double xmax = 0, ylo = INFINITY, yhi = -INFINITY;
  for (const std::string& organ : a.organs())
    for (bool hot : {false, true}) {
      const std::map<int, std::vector<double>> curve = a.curve(organ, hot ? "hot" : "cold", dsc);
      if (curve.empty()) continue;
      Series s{organ, hot, {}, {}, {}, {}};
      for (const auto& [it, values] : curve) {
        const stats::Summary sum = stats::summarize(values);
        s.x.push_back(it);
        s.mean.push_back(sum.mean);
        s.low.push_back(sum.ci_low);
        s.high.push_back(sum.ci_high);
        xmax = std::max(xmax, static_cast<double>(it));
        ylo = std::min(ylo, sum.ci_low);
        yhi = std::max(yhi, sum.ci_high);
      }
      series.push_back(std::move(s));
    }
  if (series.empty()) return "";
  if (dsc) {
    ylo = std::max(0.0, ylo);
    yhi = std::min(1.0, yhi);
  } else {
    ylo = std::max(0.0, ylo);
  }
  if (!(yhi > ylo)) yhi = ylo + 1e-3;
  const double pad = 0.04 * (yhi - ylo);
  const Frame f{80, 560, 50, 380, 0, std::max(1.0, xmax), dsc ? std::max(0.0, ylo - pad) : std::max(0.0, ylo - pad), yhi + pad};
  Svg svg(760, 450);
  const std::string what = dsc ? "DSC (64^3) vs the truth" : "mean distance to the truth (mm)";
  svg.title("Fig. 6: " + what + " against the iteration, cold (dashed) and hot (solid) start");
  svg.text(380, 24, "Fig. 6: " + what + " vs iteration", text_style(15, TextAnchor::middle));
  axes(svg, f, "iteration", dsc ? "DSC" : "mean distance (mm)", true);
  int organ_index = 0;
  std::string previous;
  double legend_y = 70;
  for (const Series& s : series) {
    if (s.organ != previous) ++organ_index;
    previous = s.organ;
    const char* colour = organ_colour(s.organ, organ_index - 1);
    std::vector<SvgPoint> band, line;
    for (std::size_t i = 0; i < s.x.size(); ++i) band.push_back({f.x(s.x[i]), f.y(std::clamp(s.high[i], f.y0, f.y1))});
    for (std::size_t i = s.x.size(); i-- > 0;) band.push_back({f.x(s.x[i]), f.y(std::clamp(s.low[i], f.y0, f.y1))});
    for (std::size_t i = 0; i < s.x.size(); ++i) line.push_back({f.x(s.x[i]), f.y(std::clamp(s.mean[i], f.y0, f.y1))});
    svg.polygon(band, fill_style(colour, 0.15));
    svg.polyline(line, stroke_style(colour, 2, s.hot ? "" : "6,4"));
    svg.line(580, legend_y, 610, legend_y, stroke_style(colour, 2, s.hot ? "" : "6,4"));
    svg.text(616, legend_y + 4, s.organ + (s.hot ? " hot (network)" : " cold (template)"), text_style(11));
    legend_y += 20;
  }
  return svg.str();
}

std::string box_plot_figure(const Aggregates& a, Metric metric, const std::string& title) {
  struct Box {
    std::string organ, method;
    int method_index;
    std::vector<double> v;
  };
  std::vector<Box> boxes;
  std::vector<std::string> methods;
  for (const std::string& m : a.methods()) {
    bool any = false;
    for (const std::string& organ : a.organs()) any = any || !a.values(organ, m, metric).empty();
    if (any) methods.push_back(m);
  }
  double lo = INFINITY, hi = -INFINITY;
  for (const std::string& organ : a.organs())
    for (std::size_t k = 0; k < methods.size(); ++k) {
      std::vector<double> v = a.values(organ, methods[k], metric);
      if (v.empty()) continue;
      std::sort(v.begin(), v.end());
      lo = std::min(lo, v.front());
      hi = std::max(hi, v.back());
      boxes.push_back({organ, methods[k], static_cast<int>(k), std::move(v)});
    }
  if (boxes.empty()) return "";
  if (!(hi > lo)) hi = lo + 1e-3;
  std::vector<std::string> organs;
  for (const Box& b : boxes)
    if (std::find(organs.begin(), organs.end(), b.organ) == organs.end()) organs.push_back(b.organ);
  const double slot = 22, gap = 30;
  const double plot_width = organs.size() * (methods.size() * slot + gap);
  const double left = 80, width = left + plot_width + 180;
  const double pad = 0.05 * (hi - lo);
  const Frame f{left, left + plot_width, 50, 370, 0, 1, std::max(0.0, lo - pad), hi + pad};
  Svg svg(std::max(width, 420.0), 440);
  svg.title(title);
  svg.text(svg.width() / 2, 24, title, text_style(15, TextAnchor::middle));
  axes(svg, f, "", info(metric).label, false);
  for (std::size_t g = 0; g < organs.size(); ++g) {
    const double x0 = left + g * (methods.size() * slot + gap) + gap / 2;
    svg.text(x0 + methods.size() * slot / 2, f.bottom + 20, organs[g], text_style(12, TextAnchor::middle));
    for (const Box& b : boxes) {
      if (b.organ != organs[g]) continue;
      const double cx = x0 + (b.method_index + 0.5) * slot;
      const char* colour = method_colour(b.method_index);
      const double q1 = quantile(b.v, 0.25), q2 = quantile(b.v, 0.5), q3 = quantile(b.v, 0.75), iqr = q3 - q1;
      double wlo = q1, whi = q3;
      for (double v : b.v) {
        if (v >= q1 - 1.5 * iqr) wlo = std::min(wlo, v);
        if (v <= q3 + 1.5 * iqr) whi = std::max(whi, v);
      }
      svg.line(cx, f.y(wlo), cx, f.y(q1), stroke_style(colour));
      svg.line(cx, f.y(q3), cx, f.y(whi), stroke_style(colour));
      SvgStyle box = stroke_style(colour, 1.5);
      box.fill = "white";
      svg.rect(cx - slot * 0.35, f.y(q3), slot * 0.7, f.y(q1) - f.y(q3), box);
      svg.line(cx - slot * 0.35, f.y(q2), cx + slot * 0.35, f.y(q2), stroke_style(colour, 2));
      for (double v : b.v)
        if (v < wlo || v > whi) svg.circle(cx, f.y(v), 2.5, fill_style(colour));
    }
  }
  double legend_y = 60;
  for (std::size_t k = 0; k < methods.size(); ++k) {
    svg.rect(f.right + 20, legend_y - 8, 12, 12, fill_style(method_colour(static_cast<int>(k))));
    svg.text(f.right + 38, legend_y + 2, methods[k], text_style(11));
    legend_y += 18;
  }
  return svg.str();
}

}  // namespace pm::eval
