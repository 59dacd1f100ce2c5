#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>

#include "common/error.h"
#include "common/svg.h"
#include "tests/support/xml.h"

using namespace pm;

TEST_CASE("svg: a well-formed document with every element kind, escaped text, fixed number format") {
  Svg svg(200, 100);
  svg.title("a & b");
  svg.line(0, 0, 10.005, 20, stroke_style("black"));
  svg.polyline({{1, 2}, {3.25, 4.5}}, stroke_style("#1f77b4", 2, "6,4"));
  svg.polygon({{0, 0}, {5, 0}, {5, 5}}, fill_style("#ff7f0e", 0.25));
  SvgStyle outlined = stroke_style("red");
  outlined.fill = "white";
  svg.rect(1, 1, 10, 10, outlined);
  svg.circle(50, 50, 3, fill_style("green"));
  svg.text(100, 50, "DSC <64^3> \"x\" 'y'", text_style(14, TextAnchor::middle, -90));
  const std::string doc = svg.str();
  const test::XmlElement root = test::parse_xml(doc);
  CHECK(root.name == "svg");
  CHECK(root.attribute("viewBox") == "0 0 200 100");
  CHECK(root.attribute("xmlns") == "http://www.w3.org/2000/svg");
  CHECK(root.find_all("title").at(0)->text == "a & b");
  CHECK(root.find_all("line").size() == 1);
  CHECK(root.find_all("line")[0]->attribute("x2") == "10.01");  // 2 decimals (rounded)
  CHECK(root.find_all("polyline")[0]->attribute("points") == "1,2 3.25,4.5");
  CHECK(root.find_all("polyline")[0]->attribute("stroke-dasharray") == "6,4");
  CHECK(root.find_all("polygon")[0]->attribute("opacity") == "0.25");
  CHECK(root.find_all("rect").size() == 2);  // the white background and ours
  CHECK(root.find_all("circle")[0]->attribute("r") == "3");
  const test::XmlElement* text = root.find_all("text").at(0);
  CHECK(text->text == "DSC <64^3> \"x\" 'y'");
  CHECK(text->attribute("text-anchor") == "middle");
  CHECK(text->attribute("transform") == "rotate(-90 100 50)");
  CHECK(svg.str() == doc);  // same calls, same bytes
}

TEST_CASE("svg: non-finite coordinates and bad sizes are refused") {
  Svg svg(10, 10);
  CHECK_THROWS_AS(svg.line(0, 0, NAN, 1, {}), InputError);
  CHECK_THROWS_AS(svg.polyline({{0, 0}, {INFINITY, 1}}, {}), InputError);
  CHECK_THROWS_AS(Svg(0, 10), InputError);
}

TEST_CASE("xml test reader: rejects what is not well-formed") {
  CHECK_THROWS_AS(test::parse_xml("<a><b></a>"), std::runtime_error);
  CHECK_THROWS_AS(test::parse_xml("<a x=\"1\" x=\"2\"/>"), std::runtime_error);
  CHECK_THROWS_AS(test::parse_xml("<a>&nbsp;</a>"), std::runtime_error);
  CHECK_THROWS_AS(test::parse_xml("<a/><b/>"), std::runtime_error);
  CHECK_THROWS_AS(test::parse_xml("<a x=1/>"), std::runtime_error);
  CHECK_THROWS_AS(test::parse_xml("<a>"), std::runtime_error);
  CHECK(test::parse_xml("<?xml version=\"1.0\"?><!-- c --><a k='v'>t&amp;u<b/></a>").text == "t&u");
}
