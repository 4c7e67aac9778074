// Line plots drawn into an Image: stacked panels sharing one x axis, each with a title, y
// ticks, a legend, an optional dashed threshold line and vertical event markers. Small and
// dependency-free; used for the report's metric-over-time pictures.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "sim/render/image.h"

namespace kinema::sim {

// The plots' colours (matplotlib's "tab10" palette and a grey).
inline constexpr Rgb kPlotBlue{31, 119, 180};  // the default series colour
inline constexpr Rgb kPlotGreen{44, 160, 44};
inline constexpr Rgb kPlotPurple{148, 103, 189};
inline constexpr Rgb kPlotRed{214, 39, 40};  // thresholds and event markers
inline constexpr Rgb kPlotGrey{110, 110, 110};

struct PlotSeries {
  std::string label;      // legend text
  std::vector<double> x;  // [n] e.g. time, s
  std::vector<double> y;  // [n] NaN values leave a gap
  Rgb color = kPlotBlue;
};

struct PlotPanel {
  std::string title;  // with units, e.g. "ground penetration (m)"
  std::vector<PlotSeries> series;
  std::optional<double> threshold;  // drawn dashed in red, and included in the y range
  std::string threshold_label = "limit";
  bool include_zero = true;  // the y range always contains 0
};

struct PlotOptions {
  std::string title;                 // above the first panel
  std::string x_label = "time (s)";  // under the last panel
  int width = 960;                   // pixels
  int panel_height = 170;            // pixels per panel, axes and title included
  std::vector<double> markers;       // x positions of events, drawn as vertical red lines
  std::string marker_label;          // legend text for the markers ("fall")
};

// Throws ImageError for no panels or a size the Image cannot hold.
Image DrawPlot(const std::vector<PlotPanel>& panels, const PlotOptions& options);

// About `target` round tick values covering [lo, hi] (steps of 1, 2 or 5 times a power of ten),
// the first at or below lo and the last at or above hi. lo == hi is widened around the value.
std::vector<double> NiceTicks(double lo, double hi, int target);
// A tick label with as many decimals as the tick step needs ("0.25", "1e-05" for tiny steps).
std::string FormatTick(double value, double step);

}  // namespace kinema::sim
