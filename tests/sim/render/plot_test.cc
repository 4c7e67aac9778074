#include "sim/render/plot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace kinema::sim {
namespace {

int CountColor(const Image& image, Rgb c) {
  int n = 0;
  for (int y = 0; y < image.height(); ++y) {
    for (int x = 0; x < image.width(); ++x) n += image.At(x, y) == c;
  }
  return n;
}

TEST(PlotTest, NiceTicksCoverTheRangeWithRoundSteps) {
  EXPECT_EQ(NiceTicks(0.0, 1.0, 5), (std::vector<double>{0.0, 0.2, 0.4, 0.6, 0.8, 1.0}));
  EXPECT_EQ(NiceTicks(0.0, 8.0, 10), (std::vector<double>{0, 1, 2, 3, 4, 5, 6, 7, 8}));
  const std::vector<double> t = NiceTicks(-0.013, 0.047, 4);
  EXPECT_LE(t.front(), -0.013);
  EXPECT_GE(t.back(), 0.047);
  const double step = t[1] - t[0];
  EXPECT_NEAR(step, 0.02, 1e-12);
  // A flat range is widened; non-finite input gives a default.
  const std::vector<double> flat = NiceTicks(2.0, 2.0, 4);
  EXPECT_LT(flat.front(), 2.0);
  EXPECT_GT(flat.back(), 2.0);
  EXPECT_EQ(NiceTicks(NAN, 1.0, 4).size(), 2u);
}

TEST(PlotTest, TickLabelsUseTheStepsDecimals) {
  EXPECT_EQ(FormatTick(0.25, 0.05), "0.25");
  EXPECT_EQ(FormatTick(3.0, 1.0), "3");
  EXPECT_EQ(FormatTick(0.004, 0.002), "0.004");
  EXPECT_EQ(FormatTick(2e-5, 1e-5), "2e-05");
}

TEST(PlotTest, DrawsSeriesThresholdAndMarkersInTheirColours) {
  PlotPanel panel;
  panel.title = "test (m)";
  PlotSeries s;
  s.label = "values";
  s.color = {10, 200, 30};
  for (int i = 0; i <= 100; ++i) {
    s.x.push_back(i * 0.1);
    s.y.push_back(std::sin(i * 0.1));
  }
  s.y[50] = std::numeric_limits<double>::quiet_NaN();  // a gap, not a crash
  panel.series = {s};
  panel.threshold = 0.5;
  PlotOptions options;
  options.title = "Title";
  options.markers = {3.0};
  options.marker_label = "event";
  const Image image = DrawPlot({panel, panel}, options);
  EXPECT_EQ(image.width(), options.width);
  EXPECT_GT(CountColor(image, s.color), 2 * 300);    // two panels of a 2-pixel line
  EXPECT_GT(CountColor(image, {214, 39, 40}), 100);  // threshold and marker red
  EXPECT_THROW(DrawPlot({}, options), ImageError);
}

TEST(PlotTest, EmptySeriesStillDrawsAxes) {
  PlotPanel panel;
  panel.title = "nothing yet";
  panel.series = {PlotSeries{}};
  const Image image = DrawPlot({panel}, PlotOptions{});
  EXPECT_GT(CountColor(image, {90, 90, 90}), 100);  // the frame and tick labels
}

}  // namespace
}  // namespace kinema::sim
