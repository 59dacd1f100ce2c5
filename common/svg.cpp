#include "common/svg.h"

#include <cmath>
#include <cstdio>

#include "common/error.h"

namespace pm {

namespace {

// At most 2 decimals, trailing zeros dropped: "12", "12.5", "-0.25".
std::string num(double v) {
  if (!std::isfinite(v)) throw InputError("svg: a coordinate is not finite");
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.2f", v);
  std::string s = buffer;
  while (s.back() == '0') s.pop_back();
  if (s.back() == '.') s.pop_back();
  if (s == "-0") s = "0";
  return s;
}

std::string style_attributes(const SvgStyle& s) {
  std::string a = " fill=\"" + xml_escape(s.fill) + "\" stroke=\"" + xml_escape(s.stroke) + "\"";
  if (s.stroke != "none") a += " stroke-width=\"" + num(s.stroke_width) + "\"";
  if (!s.dash.empty()) a += " stroke-dasharray=\"" + xml_escape(s.dash) + "\"";
  if (s.opacity < 1) a += " opacity=\"" + num(s.opacity) + "\"";
  return a;
}

std::string points_attribute(const std::vector<SvgPoint>& points) {
  std::string p;
  for (const SvgPoint& q : points) {
    if (!p.empty()) p += ' ';
    p += num(q.x) + ',' + num(q.y);
  }
  return p;
}

}  // namespace

std::string xml_escape(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      case '\'': out += "&apos;"; break;
      default: out += c;
    }
  }
  return out;
}

Svg::Svg(double width, double height) : width_(width), height_(height) {
  if (!(width > 0 && height > 0) || !std::isfinite(width) || !std::isfinite(height))
    throw InputError("svg: width and height must be positive");
}

void Svg::line(double x1, double y1, double x2, double y2, const SvgStyle& style) {
  elements_.push_back("<line x1=\"" + num(x1) + "\" y1=\"" + num(y1) + "\" x2=\"" + num(x2) + "\" y2=\"" + num(y2) + "\"" +
                      style_attributes(style) + "/>");
}

void Svg::polyline(const std::vector<SvgPoint>& points, const SvgStyle& style) {
  if (points.empty()) return;
  elements_.push_back("<polyline points=\"" + points_attribute(points) + "\"" + style_attributes(style) + "/>");
}

void Svg::polygon(const std::vector<SvgPoint>& points, const SvgStyle& style) {
  if (points.empty()) return;
  elements_.push_back("<polygon points=\"" + points_attribute(points) + "\"" + style_attributes(style) + "/>");
}

void Svg::rect(double x, double y, double width, double height, const SvgStyle& style) {
  elements_.push_back("<rect x=\"" + num(x) + "\" y=\"" + num(y) + "\" width=\"" + num(std::max(0.0, width)) +
                      "\" height=\"" + num(std::max(0.0, height)) + "\"" + style_attributes(style) + "/>");
}

void Svg::circle(double cx, double cy, double r, const SvgStyle& style) {
  elements_.push_back("<circle cx=\"" + num(cx) + "\" cy=\"" + num(cy) + "\" r=\"" + num(r) + "\"" +
                      style_attributes(style) + "/>");
}

void Svg::text(double x, double y, const std::string& text, const SvgTextStyle& style) {
  static const char* anchors[] = {"start", "middle", "end"};
  std::string e = "<text x=\"" + num(x) + "\" y=\"" + num(y) + "\" font-size=\"" + num(style.size) +
                  "\" font-family=\"sans-serif\" text-anchor=\"" + anchors[static_cast<int>(style.anchor)] + "\" fill=\"" +
                  xml_escape(style.fill) + "\"";
  if (style.bold) e += " font-weight=\"bold\"";
  if (style.rotate != 0) e += " transform=\"rotate(" + num(style.rotate) + ' ' + num(x) + ' ' + num(y) + ")\"";
  elements_.push_back(e + ">" + xml_escape(text) + "</text>");
}

void Svg::title(const std::string& text) { title_ = text; }

std::string Svg::str() const {
  std::string s = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" version=\"1.1\" width=\"" +
                  num(width_) + "\" height=\"" + num(height_) + "\" viewBox=\"0 0 " + num(width_) + ' ' + num(height_) + "\">\n";
  if (!title_.empty()) s += "<title>" + xml_escape(title_) + "</title>\n";
  s += "<rect x=\"0\" y=\"0\" width=\"" + num(width_) + "\" height=\"" + num(height_) + "\" fill=\"white\"/>\n";
  for (const std::string& e : elements_) s += e + '\n';
  return s + "</svg>\n";
}

}  // namespace pm
