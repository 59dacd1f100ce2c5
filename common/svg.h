// A small SVG 1.1 writer for figures (lines, polylines, filled polygons, rectangles, circles,
// text), so that evaluation plots need no plotting library. Coordinates are user units with the
// origin at the top left (y down), as in SVG; the caller maps data to them.
//
//   Svg svg(640, 400);
//   svg.polyline({{10, 10}, {100, 50}}, stroke_style("#1f77b4", 2));
//   svg.text(320, 20, "Title", text_style(14, TextAnchor::middle));
//   write_file_atomic("fig.svg", svg.str());
//
// Numbers are written with at most 2 decimals (same input, same bytes); text is XML-escaped.
// Non-finite coordinates throw InputError (they would make an unreadable file).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace pm {

struct SvgPoint {
  double x = 0, y = 0;
};

struct SvgStyle {
  std::string stroke = "none";  // a colour ("#rrggbb", "black") or "none"
  double stroke_width = 1;
  std::string fill = "none";
  double opacity = 1;        // of the fill and stroke together
  std::string dash;          // stroke-dasharray, e.g. "6,4"; empty: solid
};

// The two usual styles: a stroked line, a filled shape without outline.
inline SvgStyle stroke_style(std::string color, double width = 1, std::string dash = {}) {
  SvgStyle s;
  s.stroke = std::move(color);
  s.stroke_width = width;
  s.dash = std::move(dash);
  return s;
}
inline SvgStyle fill_style(std::string color, double opacity = 1) {
  SvgStyle s;
  s.fill = std::move(color);
  s.opacity = opacity;
  return s;
}

enum class TextAnchor { start, middle, end };

struct SvgTextStyle {
  double size = 12;
  TextAnchor anchor = TextAnchor::start;
  std::string fill = "black";
  double rotate = 0;  // degrees, about the anchor point
  bool bold = false;
};

inline SvgTextStyle text_style(double size, TextAnchor anchor = TextAnchor::start, double rotate = 0) {
  SvgTextStyle s;
  s.size = size;
  s.anchor = anchor;
  s.rotate = rotate;
  return s;
}

class Svg {
public:
  Svg(double width, double height);

  void line(double x1, double y1, double x2, double y2, const SvgStyle& style);
  void polyline(const std::vector<SvgPoint>& points, const SvgStyle& style);
  void polygon(const std::vector<SvgPoint>& points, const SvgStyle& style);
  void rect(double x, double y, double width, double height, const SvgStyle& style);
  void circle(double cx, double cy, double r, const SvgStyle& style);
  void text(double x, double y, const std::string& text, const SvgTextStyle& style = {});
  // <title> of the document (shown by viewers, read by screen readers).
  void title(const std::string& text);

  double width() const { return width_; }
  double height() const { return height_; }
  // The whole document, newline-terminated.
  std::string str() const;

private:
  double width_, height_;
  std::string title_;
  std::vector<std::string> elements_;
};

// Escapes &, <, >, " and ' for XML text and attribute values.
std::string xml_escape(const std::string& text);

}  // namespace pm
