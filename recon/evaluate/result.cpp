#include "recon/evaluate/result.h"

#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "common/error.h"

namespace pm::eval {

namespace {

std::string number(double v) {
  if (std::isnan(v)) return "nan";
  char buffer[40];
  std::snprintf(buffer, sizeof buffer, "%.17g", v);
  return buffer;
}

double parse_number(const std::string& s, const std::string& source) {
  if (s == "nan") return NAN;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0') throw InputError(source + ": bad number '" + s + "'");
  return v;
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '\\') out += "\\\\";
    else if (c == '\n') out += "\\n";
    else out += c;
  }
  return out;
}

std::string unescape(const std::string& s) {
  std::string out;
  for (std::size_t i = 0; i < s.size(); ++i) {
    if (s[i] == '\\' && i + 1 < s.size()) {
      out += s[i + 1] == 'n' ? '\n' : s[i + 1];
      ++i;
    } else {
      out += s[i];
    }
  }
  return out;
}

}  // namespace

const std::array<MetricInfo, kMetricCount>& metric_infos() {
  static const std::array<MetricInfo, kMetricCount> infos{{
      {Metric::cd, "cd", "CD", Better::lower},
      {Metric::cd_mm2, "cd_mm2", "CD (mm^2)", Better::lower},
      {Metric::dsc64, "dsc64", "DSC", Better::higher},
      {Metric::nc, "nc", "NC", Better::lower},
      {Metric::ls, "ls", "LS", Better::lower},
      {Metric::elc, "elc", "ELC", Better::lower},
      {Metric::mean_distance, "mean_distance_mm", "mean dist (mm)", Better::lower},
      {Metric::hd95, "hd95_mm", "HD95 (mm)", Better::lower},
      {Metric::native_dsc, "native_dsc", "native DSC", Better::higher},
      {Metric::self_intersecting_faces, "self_intersecting_faces_pct", "self-int. faces (%)", Better::lower},
      {Metric::fe_ready, "fe_ready", "FE-ready", Better::higher},
      {Metric::vertices, "vertices", "vertices", Better::none},
      {Metric::seconds, "seconds", "time (s)", Better::lower},
      {Metric::iterations, "iterations", "iterations", Better::none},
      {Metric::tets, "tets", "tets", Better::none},
      {Metric::tets_inverted, "tets_inverted", "inverted tets", Better::lower},
      {Metric::sicn_min, "sicn_min", "minSICN", Better::higher},
      {Metric::sicn_worst10, "sicn_worst10", "SICN 10 worst", Better::higher},
      {Metric::sige_min, "sige_min", "minSIGE", Better::higher},
      {Metric::sige_worst10, "sige_worst10", "SIGE 10 worst", Better::higher},
      {Metric::gamma_min, "gamma_min", "Gamma", Better::higher},
      {Metric::gamma_worst10, "gamma_worst10", "Gamma 10 worst", Better::higher},
      {Metric::tet_seconds, "tet_seconds", "tet time (s)", Better::lower},
  }};
  return infos;
}

const MetricInfo& info(Metric m) { return metric_infos()[static_cast<std::size_t>(m)]; }

std::string serialize(const OrganResult& r) {
  std::ostringstream s;
  s << "scan " << escape(r.scan) << '\n'
    << "placement " << r.placement << '\n'
    << "organ " << escape(r.organ) << '\n'
    << "method " << escape(r.method) << '\n'
    << "error " << escape(r.error) << '\n'
    << "tet_error " << escape(r.tet_error) << '\n';
  for (const MetricInfo& m : metric_infos()) s << m.key << ' ' << number(r[m.metric]) << '\n';
  for (const CurvePoint& p : r.curve)
    s << "curve " << p.iteration << ' ' << number(p.dsc64) << ' ' << number(p.mean_distance) << '\n';
  s << "end\n";
  return s.str();
}

OrganResult parse_result(const std::string& text, const std::string& source) {
  OrganResult r;
  std::istringstream in(text);
  std::string line;
  bool ended = false;
  std::array<bool, kMetricCount> seen{};
  while (std::getline(in, line)) {
    if (line == "end") {
      ended = true;
      break;
    }
    const std::size_t space = line.find(' ');
    const std::string key = line.substr(0, space);
    const std::string value = space == std::string::npos ? std::string() : line.substr(space + 1);
    if (key == "scan") r.scan = unescape(value);
    else if (key == "placement") r.placement = static_cast<int>(parse_number(value, source));
    else if (key == "organ") r.organ = unescape(value);
    else if (key == "method") r.method = unescape(value);
    else if (key == "error") r.error = unescape(value);
    else if (key == "tet_error") r.tet_error = unescape(value);
    else if (key == "curve") {
      std::istringstream c(value);
      std::string a, b, d;
      if (!(c >> a >> b >> d)) throw InputError(source + ": bad curve line");
      r.curve.push_back({static_cast<int>(parse_number(a, source)), parse_number(b, source), parse_number(d, source)});
    } else {
      bool known = false;
      for (const MetricInfo& m : metric_infos())
        if (key == m.key) {
          r[m.metric] = parse_number(value, source);
          seen[static_cast<std::size_t>(m.metric)] = known = true;
        }
      if (!known) throw InputError(source + ": unknown field '" + key + "'");
    }
  }
  if (!ended) throw InputError(source + ": truncated result (no end line)");
  for (const MetricInfo& m : metric_infos())
    if (!seen[static_cast<std::size_t>(m.metric)]) throw InputError(source + std::string(": missing field '") + m.key + "'");
  return r;
}

}  // namespace pm::eval
