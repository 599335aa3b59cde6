#include "io/chart.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include <evdenoise/error.hpp>

namespace evd {

namespace {

struct Colour {
  double r, g, b;
};
// Ten hues that stay apart for the usual forms of colour blindness (Tableau 10).
constexpr Colour kPalette[] = {{0.12, 0.47, 0.71}, {1.00, 0.50, 0.05}, {0.17, 0.63, 0.17}, {0.84, 0.15, 0.16}, {0.58, 0.40, 0.74},
                               {0.55, 0.34, 0.29}, {0.89, 0.47, 0.76}, {0.50, 0.50, 0.50}, {0.74, 0.74, 0.13}, {0.09, 0.75, 0.81}};

constexpr double kLeft = 72, kRight = 290, kTop = 40, kBottom = 56;

struct Range {
  double lo, hi;
};

Range data_range(const Chart& chart, bool along_x) {
  Range r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (const auto& s : chart.series)
    for (const double v : along_x ? s.x : s.y)
      if (std::isfinite(v)) r.lo = std::min(r.lo, v), r.hi = std::max(r.hi, v);
  const auto& lo = along_x ? chart.x_min : chart.y_min;
  const auto& hi = along_x ? chart.x_max : chart.y_max;
  if (lo) r.lo = *lo;
  if (hi) r.hi = *hi;
  if (!std::isfinite(r.lo) || !std::isfinite(r.hi)) r = {0, 1};
  if (r.hi <= r.lo) r.hi = r.lo + 1;
  return r;
}

// A step of 1, 2 or 5 times a power of ten that gives about five ticks.
double tick_step(Range r) {
  const double raw = (r.hi - r.lo) / 5;
  const double power = std::pow(10.0, std::floor(std::log10(raw)));
  for (const double m : {1.0, 2.0, 5.0})
    if (raw <= m * power) return m * power;
  return 10 * power;
}

std::string tick_text(double v, double step) {
  char text[32];
  const int decimals = step >= 1 ? 0 : static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
  std::snprintf(text, sizeof text, "%.*f", decimals, std::abs(v) < step * 1e-9 ? 0.0 : v);
  return text;
}

void draw_text(cairo_t* cr, const std::string& text, double x, double y, double align_x, double align_y, double size, bool bold = false) {
  cairo_select_font_face(cr, "DejaVu Sans", CAIRO_FONT_SLANT_NORMAL, bold ? CAIRO_FONT_WEIGHT_BOLD : CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_text_extents_t ext;
  cairo_text_extents(cr, text.c_str(), &ext);
  cairo_move_to(cr, x - ext.width * align_x - ext.x_bearing, y - ext.height * align_y - ext.y_bearing);
  cairo_show_text(cr, text.c_str());
}

void draw_chart(cairo_t* cr, const Chart& chart, double top, double width, double height) {
  const Range xr = data_range(chart, true), yr = data_range(chart, false);
  const double x0 = kLeft, x1 = width - kRight, y0 = top + height - kBottom, y1 = top + kTop;
  const auto px = [&](double v) { return x0 + (v - xr.lo) / (xr.hi - xr.lo) * (x1 - x0); };
  const auto py = [&](double v) { return y0 - (v - yr.lo) / (yr.hi - yr.lo) * (y0 - y1); };

  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  draw_text(cr, chart.title, (x0 + x1) / 2, top + 12, 0.5, 0, 15, true);
  draw_text(cr, chart.x_label, (x0 + x1) / 2, y0 + 36, 0.5, 0, 13);
  cairo_save(cr);
  cairo_translate(cr, 18, (y0 + y1) / 2);
  cairo_rotate(cr, -M_PI / 2);
  draw_text(cr, chart.y_label, 0, 0, 0.5, 0.5, 13);
  cairo_restore(cr);

  // Grid and ticks.
  cairo_set_line_width(cr, 1);
  for (const bool along_x : {true, false}) {
    const Range r = along_x ? xr : yr;
    const double step = tick_step(r);
    for (double v = std::ceil(r.lo / step - 1e-9) * step; v <= r.hi + step * 1e-9; v += step) {
      cairo_set_source_rgb(cr, 0.9, 0.9, 0.9);
      if (along_x) {
        cairo_move_to(cr, px(v), y0), cairo_line_to(cr, px(v), y1);
      } else {
        cairo_move_to(cr, x0, py(v)), cairo_line_to(cr, x1, py(v));
      }
      cairo_stroke(cr);
      cairo_set_source_rgb(cr, 0.25, 0.25, 0.25);
      if (along_x)
        draw_text(cr, tick_text(v, step), px(v), y0 + 6, 0.5, 0, 11);
      else
        draw_text(cr, tick_text(v, step), x0 - 6, py(v), 1, 0.5, 11);
    }
  }
  cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
  cairo_rectangle(cr, x0, y1, x1 - x0, y0 - y1);
  cairo_stroke(cr);

  cairo_save(cr);
  cairo_rectangle(cr, x0, y1, x1 - x0, y0 - y1);
  cairo_clip(cr);
  if (chart.diagonal) {
    const double dash[] = {4, 4};
    cairo_set_dash(cr, dash, 2, 0);
    cairo_set_source_rgb(cr, 0.6, 0.6, 0.6);
    cairo_move_to(cr, px(std::max(xr.lo, yr.lo)), py(std::max(xr.lo, yr.lo)));
    cairo_line_to(cr, px(std::min(xr.hi, yr.hi)), py(std::min(xr.hi, yr.hi)));
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
  }
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    const ChartSeries& series = chart.series[s];
    const Colour c = kPalette[s % std::size(kPalette)];
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_set_line_width(cr, 2);
    const double dash[] = {7, 4};
    cairo_set_dash(cr, series.dashed ? dash : nullptr, series.dashed ? 2 : 0, 0);
    bool drawing = false;
    const std::size_t n = std::min(series.x.size(), series.y.size());
    for (std::size_t i = 0; i < n; ++i) {
      if (!std::isfinite(series.x[i]) || !std::isfinite(series.y[i])) {
        drawing = false;
        continue;
      }
      drawing ? cairo_line_to(cr, px(series.x[i]), py(series.y[i])) : cairo_move_to(cr, px(series.x[i]), py(series.y[i]));
      drawing = true;
    }
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    if (series.markers)
      for (std::size_t i = 0; i < n; ++i)
        if (std::isfinite(series.x[i]) && std::isfinite(series.y[i])) {
          cairo_arc(cr, px(series.x[i]), py(series.y[i]), 3, 0, 2 * M_PI);
          cairo_fill(cr);
        }
  }
  cairo_restore(cr);

  // Legend to the right of the plot.
  for (std::size_t s = 0; s < chart.series.size(); ++s) {
    const Colour c = kPalette[s % std::size(kPalette)];
    const double ly = y1 + 8 + 20 * static_cast<double>(s);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_set_line_width(cr, 3);
    const double dash[] = {7, 4};
    cairo_set_dash(cr, chart.series[s].dashed ? dash : nullptr, chart.series[s].dashed ? 2 : 0, 0);
    cairo_move_to(cr, x1 + 12, ly), cairo_line_to(cr, x1 + 36, ly);
    cairo_stroke(cr);
    cairo_set_dash(cr, nullptr, 0, 0);
    cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
    draw_text(cr, chart.series[s].name, x1 + 42, ly, 0, 0.5, 11);
  }
}

}  // namespace

void write_charts_png(const std::string& path, const std::vector<Chart>& charts, int width, int chart_height) {
  const int height = chart_height * std::max<int>(1, static_cast<int>(charts.size()));
  std::unique_ptr<cairo_surface_t, decltype(&cairo_surface_destroy)> surface(
      cairo_image_surface_create(CAIRO_FORMAT_RGB24, width, height), &cairo_surface_destroy);
  std::unique_ptr<cairo_t, decltype(&cairo_destroy)> cr(cairo_create(surface.get()), &cairo_destroy);
  cairo_set_source_rgb(cr.get(), 1, 1, 1);
  cairo_paint(cr.get());
  for (std::size_t i = 0; i < charts.size(); ++i)
    draw_chart(cr.get(), charts[i], static_cast<double>(i) * chart_height, width, chart_height);
  cairo_surface_flush(surface.get());
  if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
    throw FormatError(path, 0, std::string("cannot draw the chart: ") + cairo_status_to_string(cairo_status(cr.get())));
  const cairo_status_t written = cairo_surface_write_to_png(surface.get(), path.c_str());
  if (written != CAIRO_STATUS_SUCCESS) throw FormatError(path, 0, std::string("cannot write the PNG: ") + cairo_status_to_string(written));
}

}  // namespace evd
