// Line charts written as PNG (with cairo): named series of (x, y) points on linear axes, with
// ticks, axis labels, a title and a legend; several charts stacked in one picture share its
// width. For the plots people would rather look at than read: ROC curves, SR/NR over time.
#pragma once

#include <optional>
#include <string>
#include <vector>

namespace evd {

struct ChartSeries {
  std::string name;
  std::vector<double> x, y;  // equal lengths; a NaN y breaks the line there
  bool dashed = false;
  bool markers = false;      // a dot at every point
};

struct Chart {
  std::string title, x_label, y_label;
  std::optional<double> x_min, x_max, y_min, y_max;  // unset: the data's range
  bool diagonal = false;                              // the y = x chance line (ROC)
  std::vector<ChartSeries> series;
};

// One picture, `width` pixels wide, each chart `chart_height` pixels high, stacked top to
// bottom. Throws FormatError naming the file when it cannot be written.
void write_charts_png(const std::string& path, const std::vector<Chart>& charts, int width = 1000, int chart_height = 520);

}  // namespace evd
