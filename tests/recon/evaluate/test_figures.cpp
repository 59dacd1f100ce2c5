#include <doctest/doctest.h>

#include <algorithm>

#include "recon/evaluate/aggregate.h"
#include "recon/evaluate/figures.h"
#include "tests/recon/evaluate/synthetic_rows.h"
#include "tests/support/xml.h"

using namespace pm;

namespace {

// Every coordinate attribute of the figure lies inside its viewBox.
void check_inside(const test::XmlElement& root) {
  const double w = std::stod(root.attribute("width")), h = std::stod(root.attribute("height"));
  for (const char* tag : {"line", "rect", "circle", "text"})
    for (const test::XmlElement* e : root.find_all(tag))
      for (const auto& [k, v] : e->attributes)
        if (k == "x" || k == "x1" || k == "x2" || k == "cx") CHECK((std::stod(v) >= 0 && std::stod(v) <= w));
        else if (k == "y" || k == "y1" || k == "y2" || k == "cy") CHECK((std::stod(v) >= 0 && std::stod(v) <= h));
}

}  // namespace

TEST_CASE("figures: Fig. 6 parses as SVG, one mean line and one CI band per organ and start") {
  const eval::Aggregates a(test::synthetic_rows());
  for (bool dsc : {true, false}) {
    const test::XmlElement root = test::parse_xml(eval::convergence_figure(a, dsc));
    CHECK(root.name == "svg");
    // 2 organs x {cold, hot}: a polyline and a band each.
    CHECK(root.find_all("polyline").size() == 4);
    CHECK(root.find_all("polygon").size() == 4);
    int dashed = 0;
    for (const test::XmlElement* p : root.find_all("polyline")) dashed += p->attributes.count("stroke-dasharray") ? 1 : 0;
    CHECK(dashed == 2);  // the cold starts
    bool legend = false;
    for (const test::XmlElement* t : root.find_all("text")) legend = legend || t->text == "uterus hot (network)";
    CHECK(legend);
    // 3 logged iterations per series.
    const std::string points = root.find_all("polyline")[0]->attribute("points");
    CHECK(std::count(points.begin(), points.end(), ',') == 3);
    check_inside(root);
  }
  CHECK(eval::convergence_figure(eval::Aggregates({}), true).empty());
}

TEST_CASE("figures: the box plot parses as SVG, one box per method and organ with a value") {
  const eval::Aggregates a(test::synthetic_rows());
  const test::XmlElement root = test::parse_xml(eval::box_plot_figure(a, eval::Metric::mean_distance, "distance"));
  // 2 organs x 4 methods boxes + 4 legend swatches + the background.
  CHECK(root.find_all("rect").size() == 2 * 4 + 4 + 1);
  check_inside(root);
  CHECK(eval::box_plot_figure(a, eval::Metric::gamma_min, "none").empty());
}

TEST_CASE("figures: nice ticks") {
  CHECK(eval::nice_ticks(0, 1000) == std::vector<double>{0, 200, 400, 600, 800, 1000});
  CHECK(eval::nice_ticks(0.52, 0.98).front() == doctest::Approx(0.6));
  CHECK(eval::nice_ticks(0.52, 0.98).size() == 4);
  CHECK(eval::nice_ticks(1, 1).empty());
}
