#include "nightsky/report/svg_plot.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>

namespace nightsky::svg {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kCharWidthPx = 6.4;  ///< average glyph width of the 11 px legend text

/// Appends v with one decimal (locale-free); coordinates are clamped to a sane window so that
/// an off-scale value cannot produce a huge number (the clip path hides it anyway).
void put(std::string& s, double v) {
  v = std::clamp(v, -1e5, 1e5);
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, 1);
  std::string_view out(buf, static_cast<std::size_t>(r.ptr - buf));
  if (out == "-0.0") out = "0.0";
  s.append(out);
}

void put_xy(std::string& s, char cmd, double x, double y) {
  s.push_back(cmd);
  put(s, x);
  s.push_back(',');
  put(s, y);
}

void attr(std::string& s, std::string_view name, double v) {
  s.push_back(' ');
  s.append(name);
  s.append("=\"");
  put(s, v);
  s.push_back('"');
}

void open_path(std::string& s, std::string_view cls) {
  s.append("<path class=\"");
  s.append(escape(cls));
  s.append("\" d=\"");
}

double log10_or_nan(double v) {
  return v > 0.0 ? std::log10(v) : kNaN;
}

}  // namespace

bool Range::valid() const {
  return std::isfinite(lo) && std::isfinite(hi) && hi > lo;
}

Range finite_range(std::span<const double> v) {
  Range r{std::numeric_limits<double>::infinity(), -std::numeric_limits<double>::infinity()};
  for (double x : v) {
    if (!std::isfinite(x)) continue;
    r.lo = std::min(r.lo, x);
    r.hi = std::max(r.hi, x);
  }
  if (!std::isfinite(r.lo)) return {kNaN, kNaN};
  return r;
}

Range padded(Range r, double frac) {
  if (!std::isfinite(r.lo) || !std::isfinite(r.hi)) return {-1.0, 1.0};
  if (r.hi <= r.lo) {
    const double c = r.lo;
    const double h = c == 0.0 ? 1.0 : 0.1 * std::abs(c);
    return {c - h, c + h};
  }
  const double m = frac * r.span();
  return {r.lo - m, r.hi + m};
}

Range merge(Range a, Range b) {
  const bool va = std::isfinite(a.lo) && std::isfinite(a.hi) && a.hi >= a.lo;
  const bool vb = std::isfinite(b.lo) && std::isfinite(b.hi) && b.hi >= b.lo;
  if (!va) return b;
  if (!vb) return a;
  return {std::min(a.lo, b.lo), std::max(a.hi, b.hi)};
}

std::vector<Tick> linear_ticks(Range r, int target, double min_step) {
  std::vector<Tick> ticks;
  if (!r.valid()) return ticks;
  target = std::max(target, 2);
  const double raw = std::max(r.span() / target, min_step);
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double norm = raw / mag;
  const double step = (norm < 1.5 ? 1.0 : norm < 3.5 ? 2.0 : norm < 7.5 ? 5.0 : 10.0) * mag;
  const int decimals = std::max(0, static_cast<int>(-std::floor(std::log10(step) + 1e-9)));
  const double first = std::ceil(r.lo / step - 1e-9);
  for (double k = first;; k += 1.0) {
    const double v = k * step;
    if (v > r.hi + 1e-9 * step) break;
    ticks.push_back({v, fixed(v, decimals)});
    if (ticks.size() > 100) break;  // cannot happen with a valid range; a guard
  }
  return ticks;
}

std::vector<Tick> log_ticks(Range r) {
  std::vector<Tick> ticks;
  if (!r.valid() || r.lo <= 0.0) return ticks;
  const double l0 = std::log10(r.lo), l1 = std::log10(r.hi);
  const int d0 = static_cast<int>(std::floor(l0)), d1 = static_cast<int>(std::ceil(l1));
  const auto inside = [&](double v) { return v >= r.lo * (1 - 1e-9) && v <= r.hi * (1 + 1e-9); };
  const auto label = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  // Up to 3 decades a 1-2-5 labelling keeps enough labels; wider, only the powers of ten.
  const bool narrow = l1 - l0 < 3.0;
  for (int d = d0; d <= d1; ++d) {
    const double p = std::pow(10.0, d);
    for (int m = 1; m <= 9; ++m) {
      const double v = m * p;
      if (!inside(v)) continue;
      const bool labelled = narrow ? (m == 1 || m == 2 || m == 5) : m == 1;
      ticks.push_back({v, labelled ? label(v) : std::string{}});
    }
  }
  return ticks;
}

std::vector<Tick> hour_ticks(Range hours, int target) {
  std::vector<Tick> ticks;
  if (!hours.valid()) return ticks;
  static constexpr std::array<long long, 19> kStepsS = {
      1,   2,    5,    10,   15,    30,    60,    120,   300,  600,
      900, 1800, 3600, 7200, 10800, 14400, 21600, 43200, 86400};
  const double span_s = hours.span() * 3600.0;
  long long step = kStepsS.back();
  for (long long s : kStepsS) {
    if (span_s / static_cast<double>(s) <= target) {
      step = s;
      break;
    }
  }
  const auto first =
      static_cast<long long>(std::ceil(hours.lo * 3600.0 / static_cast<double>(step) - 1e-9));
  for (long long k = first;; ++k) {
    const long long seconds = k * step;
    const double v = static_cast<double>(seconds) / 3600.0;
    if (v > hours.hi + 1e-9) break;
    const long long d = ((seconds % 86400) + 86400) % 86400;
    char buf[16];
    if (step >= 60)
      std::snprintf(buf, sizeof buf, "%02lld:%02lld", d / 3600, (d / 60) % 60);
    else
      std::snprintf(buf, sizeof buf, "%02lld:%02lld:%02lld", d / 3600, (d / 60) % 60, d % 60);
    ticks.push_back({v, buf});
    if (ticks.size() > 200) break;
  }
  return ticks;
}

Envelope decimate_minmax(std::span<const double> x, std::span<const double> y, Range x_range,
                         int columns, double max_gap) {
  Envelope e;
  e.x = x_range;
  e.columns = columns;
  if (columns <= 0 || !x_range.valid()) return e;
  const std::size_t n = std::min(x.size(), y.size());
  const double per_x = columns / x_range.span();
  std::vector<EnvelopeColumn>* seg = nullptr;
  double prev_x = kNaN;
  for (std::size_t i = 0; i < n; ++i) {
    const double xi = x[i], yi = y[i];
    if (!std::isfinite(xi) || !std::isfinite(yi) || xi < x_range.lo || xi > x_range.hi) continue;
    const int c = std::min(columns - 1, static_cast<int>((xi - x_range.lo) * per_x));
    if (seg == nullptr || xi - prev_x > max_gap) {
      e.segments.emplace_back();
      seg = &e.segments.back();
    }
    prev_x = xi;
    if (seg->empty() || seg->back().column != c) {
      seg->push_back({c, yi, yi});
    } else {
      EnvelopeColumn& col = seg->back();
      col.lo = std::min(col.lo, yi);
      col.hi = std::max(col.hi, yi);
    }
    ++e.samples;
  }
  return e;
}

Plot::Plot(std::string id, int width_px, int height_px)
    : id_(std::move(id)), width_(width_px), height_(height_px) {}

void Plot::add_class(std::string_view css_class) {
  classes_.push_back(' ');
  classes_.append(css_class);
}

double Plot::px(double x) const {
  const double w = data_width_px();
  if (x_.scale == Scale::log10) {
    const double l0 = log10_or_nan(x_.range.lo), l1 = log10_or_nan(x_.range.hi);
    return kLeft + (log10_or_nan(x) - l0) / (l1 - l0) * w;
  }
  return kLeft + (x - x_.range.lo) / x_.range.span() * w;
}

double Plot::py(double y) const {
  const double h = data_height_px();
  if (y_.scale == Scale::log10) {
    const double l0 = log10_or_nan(y_.range.lo), l1 = log10_or_nan(y_.range.hi);
    return kTop + (l1 - log10_or_nan(y)) / (l1 - l0) * h;
  }
  return kTop + (y_.range.hi - y) / y_.range.span() * h;
}

std::vector<Tick> Plot::x_ticks() const {
  if (!x_.ticks.empty()) return x_.ticks;
  return x_.scale == Scale::log10 ? log_ticks(x_.range) : linear_ticks(x_.range, 8);
}

std::vector<Tick> Plot::y_ticks() const {
  if (!y_.ticks.empty()) return y_.ticks;
  return y_.scale == Scale::log10 ? log_ticks(y_.range) : linear_ticks(y_.range, 5);
}

void Plot::hband(double y0, double y1, std::string_view cls) {
  const double a = py(y0), b = py(y1);
  if (!std::isfinite(a) || !std::isfinite(b)) return;
  open_path(body_, cls);
  put_xy(body_, 'M', kLeft, std::min(a, b));
  body_.push_back('H');
  put(body_, kLeft + data_width_px());
  body_.push_back('V');
  put(body_, std::max(a, b));
  body_.push_back('H');
  put(body_, kLeft);
  body_.append("Z\"/>");
}

void Plot::vband(double x0, double x1, std::string_view cls) {
  const double a = px(x0), b = px(x1);
  if (!std::isfinite(a) || !std::isfinite(b)) return;
  // At least 1 px wide, so that a short gap on a long night stays visible.
  const double l = std::min(a, b), r = std::max(std::max(a, b), std::min(a, b) + 1.0);
  open_path(body_, cls);
  put_xy(body_, 'M', l, kTop);
  body_.push_back('H');
  put(body_, r);
  body_.push_back('V');
  put(body_, kTop + data_height_px());
  body_.push_back('H');
  put(body_, l);
  body_.append("Z\"/>");
}

void Plot::hline(double y, std::string_view cls) {
  const double v = py(y);
  if (!std::isfinite(v)) return;
  open_path(body_, cls);
  put_xy(body_, 'M', kLeft, v);
  body_.push_back('H');
  put(body_, kLeft + data_width_px());
  body_.append("\"/>");
}

void Plot::vline(double x, std::string_view cls, std::string_view label, int label_row) {
  const double v = px(x);
  if (!std::isfinite(v)) return;
  open_path(body_, cls);
  put_xy(body_, 'M', v, kTop);
  body_.push_back('V');
  put(body_, kTop + data_height_px());
  body_.append("\"/>");
  if (!label.empty()) {
    body_.append("<text class=\"vlabel\"");
    attr(body_, "x", v + 3.0);
    attr(body_, "y", kTop + 11.0 + 12.0 * label_row);
    body_.push_back('>');
    body_.append(escape(label));
    body_.append("</text>");
  }
}

void Plot::polyline(std::span<const double> x, std::span<const double> y, std::string_view cls) {
  const std::size_t n = std::min(x.size(), y.size());
  std::string d;
  bool pen_down = false;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = px(x[i]), b = py(y[i]);
    if (!std::isfinite(a) || !std::isfinite(b)) {
      pen_down = false;
      continue;
    }
    put_xy(d, pen_down ? 'L' : 'M', a, b);
    pen_down = true;
  }
  if (d.empty()) return;
  open_path(body_, cls);
  body_.append(d);
  body_.append("\"/>");
}

void Plot::envelope(const Envelope& e, std::string_view cls) {
  if (e.columns <= 0 || !e.x.valid()) return;
  std::string d;
  const double col_w = (px(e.x.hi) - px(e.x.lo)) / e.columns;
  const double x0 = px(e.x.lo);
  for (const auto& seg : e.segments) {
    if (seg.empty()) continue;
    bool first = true;
    for (const EnvelopeColumn& c : seg) {
      put_xy(d, first ? 'M' : 'L', x0 + (c.column + 0.5) * col_w, py(c.hi));
      first = false;
    }
    for (auto it = seg.rbegin(); it != seg.rend(); ++it)
      put_xy(d, 'L', x0 + (it->column + 0.5) * col_w, py(it->lo));
    d.push_back('Z');
  }
  if (d.empty()) return;
  open_path(body_, cls);
  body_.append(d);
  body_.append("\"/>");
}

void Plot::bars(std::span<const double> edges, std::span<const double> heights,
                std::string_view cls) {
  std::string d;
  const double base = py(y_.scale == Scale::log10 ? y_.range.lo : 0.0);
  for (std::size_t i = 0; i + 1 < edges.size() && i < heights.size(); ++i) {
    if (!(heights[i] > 0.0)) continue;
    const double top = py(heights[i]);
    const double l = px(edges[i]), r = px(edges[i + 1]);
    if (!std::isfinite(top) || !std::isfinite(l) || !std::isfinite(r)) continue;
    put_xy(d, 'M', l, base);
    d.push_back('V');
    put(d, top);
    d.push_back('H');
    put(d, r);
    d.push_back('V');
    put(d, base);
    d.push_back('Z');
  }
  if (d.empty()) return;
  open_path(body_, cls);
  body_.append(d);
  body_.append("\"/>");
}

void Plot::markers(std::span<const double> x, std::span<const double> y, std::string_view cls,
                   double size_px) {
  const std::size_t n = std::min(x.size(), y.size());
  std::string d;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = px(x[i]), b = py(y[i]);
    if (!std::isfinite(a) || !std::isfinite(b)) continue;
    put_xy(d, 'M', a - 0.5 * size_px, b - 0.5 * size_px);
    d.push_back('h');
    put(d, size_px);
    d.push_back('v');
    put(d, size_px);
    d.push_back('h');
    put(d, -size_px);
    d.push_back('z');
  }
  if (d.empty()) return;
  open_path(body_, cls);
  body_.append(d);
  body_.append("\"/>");
}

void Plot::error_bars(std::span<const double> x, std::span<const double> lo,
                      std::span<const double> hi, std::string_view cls, double cap_px) {
  const std::size_t n = std::min({x.size(), lo.size(), hi.size()});
  std::string d;
  for (std::size_t i = 0; i < n; ++i) {
    const double a = px(x[i]), b0 = py(lo[i]), b1 = py(hi[i]);
    if (!std::isfinite(a) || !std::isfinite(b0) || !std::isfinite(b1)) continue;
    put_xy(d, 'M', a, b0);
    d.push_back('V');
    put(d, b1);
    put_xy(d, 'M', a - 0.5 * cap_px, b0);
    d.push_back('h');
    put(d, cap_px);
    put_xy(d, 'M', a - 0.5 * cap_px, b1);
    d.push_back('h');
    put(d, cap_px);
  }
  if (d.empty()) return;
  open_path(body_, cls);
  body_.append(d);
  body_.append("\"/>");
}

void Plot::message(std::string_view text) {
  body_.append("<text class=\"msg\"");
  attr(body_, "x", kLeft + 0.5 * data_width_px());
  attr(body_, "y", kTop + 0.5 * data_height_px());
  body_.append(" text-anchor=\"middle\">");
  body_.append(escape(text));
  body_.append("</text>");
}

/// The grid: one path for the labelled ticks, one for the minor ones.
void Plot::append_grid(std::string& s, const std::vector<Tick>& xt,
                       const std::vector<Tick>& yt) const {
  const double w = data_width_px(), h = data_height_px();
  std::string major, minor;
  for (const Tick& t : xt) {
    const double v = px(t.value);
    if (!std::isfinite(v)) continue;
    std::string& d = t.label.empty() ? minor : major;
    put_xy(d, 'M', v, kTop);
    d.push_back('v');
    put(d, h);
  }
  for (const Tick& t : yt) {
    const double v = py(t.value);
    if (!std::isfinite(v)) continue;
    std::string& d = t.label.empty() ? minor : major;
    put_xy(d, 'M', kLeft, v);
    d.push_back('h');
    put(d, w);
  }
  if (!minor.empty()) s.append("<path class=\"grid minor\" d=\"" + minor + "\"/>");
  if (!major.empty()) s.append("<path class=\"grid\" d=\"" + major + "\"/>");
}

/// The tick labels, the axis labels and the title.
void Plot::append_labels(std::string& s, const std::vector<Tick>& xt,
                         const std::vector<Tick>& yt) const {
  const double w = data_width_px(), h = data_height_px();
  for (const Tick& t : xt) {
    if (t.label.empty()) continue;
    const double v = px(t.value);
    if (!std::isfinite(v)) continue;
    s.append("<text class=\"tick\" text-anchor=\"middle\"");
    attr(s, "x", v);
    attr(s, "y", kTop + h + 15.0);
    s.append(">").append(escape(t.label)).append("</text>");
  }
  for (const Tick& t : yt) {
    if (t.label.empty()) continue;
    const double v = py(t.value);
    if (!std::isfinite(v)) continue;
    s.append("<text class=\"tick\" text-anchor=\"end\"");
    attr(s, "x", kLeft - 5.0);
    attr(s, "y", v + 4.0);
    s.append(">").append(escape(t.label)).append("</text>");
  }
  if (!x_.label.empty()) {
    s.append("<text class=\"axis-label\" text-anchor=\"middle\"");
    attr(s, "x", kLeft + 0.5 * w);
    attr(s, "y", height_ - 8.0);
    s.append(">").append(escape(x_.label)).append("</text>");
  }
  if (!y_.label.empty()) {
    const double cx = 14.0, cy = kTop + 0.5 * h;
    s.append("<text class=\"axis-label\" text-anchor=\"middle\"");
    attr(s, "x", cx);
    attr(s, "y", cy);
    s.append(" transform=\"rotate(-90 ");
    put(s, cx);
    s.push_back(' ');
    put(s, cy);
    s.append(")\">" + escape(y_.label) + "</text>");
  }
  if (!title_.empty()) {
    s.append("<text class=\"title\"");
    attr(s, "x", kLeft);
    attr(s, "y", 15.0);
    s.append(">").append(escape(title_)).append("</text>");
  }
}

/// The legend: the second header row, left-aligned under the title.
void Plot::append_legend(std::string& s) const {
  double x = kLeft;
  const double y = 33.0;
  for (const LegendEntry& entry : legend_) {
    const std::string cls = escape(entry.css_class);
    switch (entry.kind) {
      case LegendEntry::Kind::area:
        s.append("<rect class=\"" + cls + "\"");
        attr(s, "x", x);
        attr(s, "y", y - 4.0);
        attr(s, "width", 16.0);
        attr(s, "height", 8.0);
        s.append("/>");
        break;
      case LegendEntry::Kind::marker:
        s.append("<rect class=\"" + cls + "\"");
        attr(s, "x", x + 5.5);
        attr(s, "y", y - 2.5);
        attr(s, "width", 5.0);
        attr(s, "height", 5.0);
        s.append("/>");
        break;
      case LegendEntry::Kind::line:
      case LegendEntry::Kind::dashed:
        s.append("<path class=\"" + cls + "\" d=\"");
        put_xy(s, 'M', x, y);
        s.append("h16\"/>");
        break;
    }
    x += 21.0;
    s.append("<text class=\"legend\"");
    attr(s, "x", x);
    attr(s, "y", y + 4.0);
    s.append(">").append(escape(entry.label)).append("</text>");
    x += kCharWidthPx * static_cast<double>(entry.label.size()) + 16.0;
  }
}

std::string Plot::render() const {
  std::string s;
  s.reserve(body_.size() + 4096);
  const double w = data_width_px(), h = data_height_px();
  const std::string clip = "clip-" + id_;
  const auto data_rect = [&] {  // the data area's x, y, width and height attributes
    attr(s, "x", kLeft);
    attr(s, "y", kTop);
    attr(s, "width", w);
    attr(s, "height", h);
  };
  s.append("<svg id=\"" + escape(id_) + "\" class=\"" + escape(classes_) + "\" viewBox=\"0 0 " +
           std::to_string(width_) + ' ' + std::to_string(height_) + "\" width=\"" +
           std::to_string(width_) + "\" height=\"" + std::to_string(height_) +
           "\" role=\"img\" aria-label=\"" + escape(title_) + "\">");
  s.append("<defs><clipPath id=\"" + escape(clip) + "\"><rect");
  data_rect();
  s.append("/></clipPath></defs>");
  s.append("<rect class=\"area\"");
  data_rect();
  s.append("/>");

  const bool have_axes = x_.range.valid() && y_.range.valid();
  const std::vector<Tick> xt = have_axes ? x_ticks() : std::vector<Tick>{};
  const std::vector<Tick> yt = have_axes ? y_ticks() : std::vector<Tick>{};
  append_grid(s, xt, yt);

  s.append("<g clip-path=\"url(#" + escape(clip) + ")\">");
  s.append(body_);
  s.append("</g>");
  s.append("<rect class=\"frame\"");
  data_rect();
  s.append("/>");

  append_labels(s, xt, yt);
  append_legend(s);
  s.append("</svg>");
  return s;
}

std::string escape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&#39;";
        break;
      default:
        out.push_back(c);
    }
  }
  return out;
}

std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed,
                               std::clamp(decimals, 0, 17));
  std::string s(buf, static_cast<std::size_t>(r.ptr - buf));
  // "-0", "-0.00": a rounded zero has no sign.
  if (s.front() == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

}  // namespace nightsky::svg
