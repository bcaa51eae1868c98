// Minimal SVG charts for the failure studies, written without any library so that the README's
// pictures exist on a machine without matplotlib (compare/report/failure_charts.py draws the PNG and a
// finer SVG where it is installed).
#pragma once

#include <string>
#include <vector>

namespace bbm::compare::failure {

struct SvgSeries {
  std::string label;
  std::vector<double> x, y;  // points (non-finite or non-positive ones are skipped on log axes)
  bool dashed = false;
};
struct SvgPlot {
  std::string title, xlabel, ylabel;
  bool logx = true, logy = true;
  std::vector<SvgSeries> series;
};
// Plots side by side in one SVG document.
std::string svg_plots(const std::vector<SvgPlot>& plots);

// A categorical map: rows x columns of cells, each with a fill colour and a short text; a
// vertical line drawn between columns at `line_after_column` (-1: none).
struct SvgMap {
  std::string title, xlabel, ylabel;
  std::vector<std::string> columns, rows;
  std::vector<std::vector<std::string>> fill, text;  // [row][column]
  double line_after_column = -1;  // fractional column position of the predicted boundary
  std::string line_label;
};
std::string svg_maps(const std::vector<SvgMap>& maps, const std::string& legend);

}  // namespace bbm::compare::failure
