// A small SVG plot builder for the morning report: axes with ticks and labels (linear,
// log10, UTC hours), and data-space primitives (polyline, bands, min/max envelope, histogram
// bars, markers, legend). Output is inline SVG for an HTML5 page: no xmlns, no scripts, no
// external references; colours and line styles come from CSS classes the page defines, so a plot
// carries only geometry. Coordinates are written to 0.1 px.
//
// Large series are not drawn point by point: decimate_minmax() folds them into one (min, max)
// pair per pixel column, which keeps every extreme visible at a size independent of N.
#pragma once

#include "nightsky/report/layer.hpp"

#include <cstddef>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace nightsky::svg {

struct Range {
  double lo = 0.0;
  double hi = 1.0;
  bool valid() const;  ///< finite and hi > lo
  double span() const { return hi - lo; }
};

/// Range of the finite values (NaN and inf skipped); {NaN, NaN} when there are none, which
/// merge() ignores and padded() replaces.
Range finite_range(std::span<const double> v);
/// r widened by frac of its span on each side; a degenerate or invalid range becomes a valid one
/// around it (+-1, or +-10 % of |lo|).
Range padded(Range r, double frac);
/// The union of a and b (an invalid one is ignored).
Range merge(Range a, Range b);

enum class Scale { linear, log10 };

struct Tick {
  double value = 0.0;
  std::string label;  ///< empty: a minor grid line without a label
};

/// Ticks at 1, 2 or 5 x 10^k steps, about `target` of them (steps not below min_step: 1 for
/// counts), inside r; labels with the decimals the step needs.
std::vector<Tick> linear_ticks(Range r, int target = 6, double min_step = 0.0);
/// Ticks at 1..9 x 10^k inside r: labelled at 1, 2, 5 x 10^k when r spans less than 3
/// decades, else at the powers of ten only; the others are minor grid lines.
std::vector<Tick> log_ticks(Range r);
/// A time axis in hours since 00:00 UTC of the night's first day: steps of 1 s to 24 h, labels
/// hh:mm (hh:mm:ss below a minute) modulo 24 h (a night crosses midnight).
std::vector<Tick> hour_ticks(Range hours, int target = 8);

struct Axis {
  Range range;
  Scale scale = Scale::linear;
  std::string label;        ///< with its unit, e.g. "error (arcsec)"
  std::vector<Tick> ticks;  ///< empty: linear_ticks / log_ticks of range
};

/// One pixel column of a decimated series: the extremes of the samples falling into it.
struct EnvelopeColumn {
  int column = 0;
  double lo = 0.0;
  double hi = 0.0;
};

/// A series folded into pixel columns; runs of columns are broken where the series has a gap.
struct Envelope {
  Range x;
  int columns = 0;
  std::vector<std::vector<EnvelopeColumn>> segments;  ///< contiguous runs, columns ascending
  std::size_t samples = 0;                            ///< samples folded in
};

/// Min/max per column of `columns` equal columns over x_range. x ascending; samples outside
/// x_range or with a non-finite y are skipped; a run is broken where consecutive x differ by
/// more than max_gap (so a gap is not bridged by the envelope).
Envelope decimate_minmax(std::span<const double> x, std::span<const double> y, Range x_range,
                         int columns, double max_gap);

struct LegendEntry {
  enum class Kind { line, area, marker, dashed };
  std::string css_class;  ///< the class of the drawn element it explains
  std::string label;
  Kind kind = Kind::line;
};

/// One figure: a title row, a legend row, the data area with its axes. Elements are drawn in
/// call order (first = bottom), clipped to the data area, between the grid (below) and the
/// axes (above).
class Plot {
 public:
  /// Rendered as <svg id="id" class="plot ..."> with viewBox 0 0 width height.
  Plot(std::string id, int width_px, int height_px);

  void set_title(std::string title) { title_ = std::move(title); }
  void set_x(Axis a) { x_ = std::move(a); }
  void set_y(Axis a) { y_ = std::move(a); }
  void add_class(std::string_view css_class);

  /// Width of the data area, px: the column count to decimate to.
  int data_width_px() const { return width_ - kLeft - kRight; }

  void hband(double y0, double y1, std::string_view cls);  ///< full-width band between y0, y1
  void vband(double x0, double x1, std::string_view cls);  ///< full-height band between x0, x1
  void hline(double y, std::string_view cls);
  /// A full-height line; label (if any) written at its top, on text row label_row (0: first).
  void vline(double x, std::string_view cls, std::string_view label = {}, int label_row = 0);
  /// Joins the points; a non-finite x or y breaks the line.
  void polyline(std::span<const double> x, std::span<const double> y, std::string_view cls);
  /// Each segment as one closed shape (its max edge forward, min edge back).
  void envelope(const Envelope& e, std::string_view cls);
  /// Histogram bars: bar i spans edges[i] .. edges[i+1] up from 0 to heights[i].
  void bars(std::span<const double> edges, std::span<const double> heights, std::string_view cls);
  /// Small squares (size_px wide) at the points.
  void markers(std::span<const double> x, std::span<const double> y, std::string_view cls,
               double size_px = 2.0);
  /// Vertical bars from lo[i] to hi[i] at x[i], capped cap_px wide; a non-finite end (or one a
  /// log axis cannot show) leaves that bar out.
  void error_bars(std::span<const double> x, std::span<const double> lo, std::span<const double> hi,
                  std::string_view cls, double cap_px = 6.0);
  /// A message in the middle of the data area (e.g. "no data").
  void message(std::string_view text);
  void set_legend(std::vector<LegendEntry> entries) { legend_ = std::move(entries); }

  std::string render() const;

  // Layout, px.
  static constexpr int kLeft = 70;
  static constexpr int kRight = 16;
  static constexpr int kTop = 44;  ///< two header rows: title, legend
  static constexpr int kBottom = 44;

 private:
  double px(double x) const;  ///< data -> svg x; NaN when not representable (log of <= 0)
  double py(double y) const;
  double data_height_px() const { return height_ - kTop - kBottom; }
  std::vector<Tick> x_ticks() const;
  std::vector<Tick> y_ticks() const;
  // render()'s parts, appended to s.
  void append_grid(std::string& s, const std::vector<Tick>& xt, const std::vector<Tick>& yt) const;
  void append_labels(std::string& s, const std::vector<Tick>& xt,
                     const std::vector<Tick>& yt) const;
  void append_legend(std::string& s) const;

  std::string id_;
  std::string classes_ = "plot";
  int width_;
  int height_;
  std::string title_;
  Axis x_, y_;
  std::string body_;  ///< data elements, in call order
  std::vector<LegendEntry> legend_;
};

/// Escapes & < > " ' for HTML/SVG text and attribute values.
std::string escape(std::string_view text);
/// printf("%.*f") without locale surprises, "-0.0" written as "0.0"; non-finite as "-".
std::string fixed(double v, int decimals);

}  // namespace nightsky::svg
