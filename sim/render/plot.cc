#include "sim/render/plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "sim/render/font.h"

namespace kinema::sim {
namespace {

constexpr Rgb kGrid{225, 225, 225};
constexpr Rgb kAxis{90, 90, 90};
constexpr int kLeft = 78;    // pixels for the y tick labels
constexpr int kRight = 16;   // right margin
constexpr int kTop = 22;     // panel title
constexpr int kBottom = 20;  // x tick labels

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool valid() const { return lo <= hi; }
};

// A panel's plot area in the image (x from kLeft, y from top, width x height pixels) and the
// data ranges it shows.
struct PanelFrame {
  int top = 0, width = 0, height = 0;
  double x_lo = 0.0, x_hi = 1.0, y_lo = 0.0, y_hi = 1.0;
  double X(double x) const { return kLeft + (x - x_lo) / (x_hi - x_lo) * width; }
  double Y(double y) const { return top + height - (y - y_lo) / (y_hi - y_lo) * height; }
};

Range XRange(const std::vector<PlotPanel>& panels) {
  Range xr;
  for (const PlotPanel& panel : panels) {
    for (const PlotSeries& s : panel.series) {
      for (double x : s.x) xr.Add(x);
    }
  }
  return xr;
}

// The panel's values, its threshold with some headroom (so the line does not sit on the
// frame) and 0 if asked; [0, 1] when there is nothing.
Range YRange(const PlotPanel& panel) {
  Range yr;
  for (const PlotSeries& s : panel.series) {
    for (double y : s.y) yr.Add(y);
  }
  if (panel.threshold) {
    yr.Add(*panel.threshold);
    yr.Add(*panel.threshold + 0.05 * std::abs(*panel.threshold));
  }
  if (panel.include_zero) yr.Add(0.0);
  if (!yr.valid()) yr = {0.0, 1.0};
  return yr;
}

// Grid lines and tick labels of both axes, and the frame around the plot area.
void DrawAxes(Image& image, const PanelFrame& f, const std::vector<double>& xticks,
              const std::vector<double>& yticks) {
  const double ystep = yticks.size() > 1 ? yticks[1] - yticks[0] : 1.0;
  for (double t : yticks) {
    const int y = static_cast<int>(std::lround(f.Y(t)));
    image.FillRect(kLeft, y, f.width, 1, kGrid);
    const std::string label = FormatTick(t, ystep);
    DrawText(image, kLeft - 6 - TextWidth(label, 1), y - 3, label, kAxis, 1);
  }
  const double xstep = xticks.size() > 1 ? xticks[1] - xticks[0] : 1.0;
  for (double t : xticks) {
    if (t < f.x_lo - 1e-9 * xstep || t > f.x_hi + 1e-9 * xstep) continue;
    const int x = static_cast<int>(std::lround(f.X(t)));
    image.FillRect(x, f.top, 1, f.height, kGrid);
    const std::string label = FormatTick(t, xstep);
    DrawText(image, x - TextWidth(label, 1) / 2, f.top + f.height + 5, label, kAxis, 1);
  }
  image.DrawRect(kLeft, f.top, f.width + 1, f.height + 1, kAxis);
}

// A line through the finite points (a gap at each NaN), or a dot for a single point.
void DrawSeries(Image& image, const PanelFrame& f, const PlotSeries& s) {
  const size_t n = std::min(s.x.size(), s.y.size());
  for (size_t i = 1; i < n; ++i) {
    if (std::isfinite(s.y[i - 1]) && std::isfinite(s.y[i]) && std::isfinite(s.x[i - 1]) &&
        std::isfinite(s.x[i])) {
      image.DrawLine(f.X(s.x[i - 1]), f.Y(s.y[i - 1]), f.X(s.x[i]), f.Y(s.y[i]), s.color, 2);
    }
  }
  if (n == 1 && std::isfinite(s.y[0])) {
    image.FillRect(static_cast<int>(f.X(s.x[0])) - 2, static_cast<int>(f.Y(s.y[0])) - 2, 5, 5,
                   s.color);
  }
}

// The legend, right-aligned on the title line: markers, threshold, then the series.
void DrawLegend(Image& image, const PanelFrame& f, const PlotPanel& panel,
                const PlotOptions& options) {
  int x = kLeft + f.width;
  const auto legend = [&](const std::string& text, Rgb color, bool dashed) {
    x -= TextWidth(text, 1);
    DrawText(image, x, f.top - 15, text, kBlack, 1);
    x -= 22;
    if (dashed) {
      image.DrawDashedLine(x, f.top - 12, x + 16, f.top - 12, color, 3);
    } else {
      image.FillRect(x, f.top - 13, 16, 3, color);
    }
    x -= 12;
  };
  if (!options.markers.empty() && !options.marker_label.empty()) {
    legend(options.marker_label, kPlotRed, false);
  }
  if (panel.threshold) legend(panel.threshold_label, kPlotRed, true);
  for (auto it = panel.series.rbegin(); it != panel.series.rend(); ++it) {
    if (!it->label.empty()) legend(it->label, it->color, false);
  }
}

// One panel in `frame` (its top and x range set): title, axes, markers, threshold, series,
// legend.
void DrawPanel(Image& image, const PlotPanel& panel, const PlotOptions& options,
               const std::vector<double>& xticks, PanelFrame frame) {
  DrawText(image, kLeft, frame.top - 15, panel.title, kBlack, 1);
  const Range yr = YRange(panel);
  const std::vector<double> yticks = NiceTicks(yr.lo, yr.hi, 4);
  frame.y_lo = yticks.front();
  frame.y_hi = yticks.back();
  DrawAxes(image, frame, xticks, yticks);
  for (double m : options.markers) {
    if (m >= frame.x_lo && m <= frame.x_hi) {
      image.DrawLine(frame.X(m), frame.top, frame.X(m), frame.top + frame.height, kPlotRed, 1);
    }
  }
  if (panel.threshold) {
    const double y = frame.Y(*panel.threshold);
    image.DrawDashedLine(kLeft, y, kLeft + frame.width, y, kPlotRed, 5);
  }
  for (const PlotSeries& s : panel.series) DrawSeries(image, frame, s);
  DrawLegend(image, frame, panel, options);
}

}  // namespace

std::vector<double> NiceTicks(double lo, double hi, int target) {
  if (!std::isfinite(lo) || !std::isfinite(hi)) return {0.0, 1.0};
  if (lo > hi) std::swap(lo, hi);
  if (hi - lo < 1e-12 * std::max(1.0, std::abs(hi))) {
    const double pad = std::abs(lo) > 0 ? std::abs(lo) * 0.1 : 1.0;
    lo -= pad;
    hi += pad;
  }
  const double raw = (hi - lo) / std::max(1, target);
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double m : {1.0, 2.0, 5.0, 10.0}) {
    step = m * magnitude;
    if (step >= raw) break;
  }
  // Ticks as integer multiples of the step, computed so that decimal steps stay exact
  // (0.6, not 0.6000000000000001).
  const double multiple = step / magnitude;  // 1, 2, 5 or 10
  const double inverse = magnitude < 1 ? std::round(1.0 / magnitude) : 0.0;
  const auto tick = [&](double k) {
    return inverse > 0 ? k * multiple / inverse : k * multiple * magnitude;
  };
  std::vector<double> ticks;
  const double k0 = std::floor(lo / step + 1e-9);
  for (double k = k0; tick(k) < hi + step * (1 - 1e-9) && ticks.size() < 64; k += 1) {
    ticks.push_back(k == 0 ? 0.0 : tick(k));
  }
  const double first = tick(k0);
  if (ticks.size() < 2) ticks.push_back(first + step);
  return ticks;
}

std::string FormatTick(double value, double step) {
  char text[32];
  const double magnitude = std::abs(step);
  if (magnitude > 0 && (magnitude < 1e-3 || magnitude >= 1e6)) {
    std::snprintf(text, sizeof(text), "%.2g", value);
  } else {
    const int decimals =
        magnitude >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(magnitude) - 1e-9));
    std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  }
  return text;
}

Image DrawPlot(const std::vector<PlotPanel>& panels, const PlotOptions& options) {
  if (panels.empty()) throw ImageError("a plot needs at least one panel");
  const int header = options.title.empty() ? 4 : 26;
  const int footer = 22;
  const int height = header + static_cast<int>(panels.size()) * options.panel_height + footer;
  Image image(options.width, height);
  if (!options.title.empty()) {
    DrawText(image, (options.width - TextWidth(options.title, 2)) / 2, 6, options.title, kBlack, 2);
  }
  Range xr = XRange(panels);
  if (!xr.valid()) xr = {0.0, 1.0};
  const std::vector<double> xticks = NiceTicks(xr.lo, xr.hi, 10);
  PanelFrame frame;
  frame.x_lo = xr.lo;
  frame.x_hi = xr.hi > xr.lo ? xr.hi : xr.lo + 1.0;
  frame.width = options.width - kLeft - kRight;
  frame.height = options.panel_height - kTop - kBottom;
  for (size_t p = 0; p < panels.size(); ++p) {
    frame.top = header + static_cast<int>(p) * options.panel_height + kTop;
    DrawPanel(image, panels[p], options, xticks, frame);
  }
  const std::string xl = options.x_label;
  DrawText(image, kLeft + (frame.width - TextWidth(xl, 1)) / 2, height - footer + 6, xl, kBlack, 1);
  return image;
}

}  // namespace kinema::sim
