#include "recon/cli/label_args.h"

#include <cctype>
#include <charconv>
#include <set>
#include <sstream>

#include "recon/cli/args.h"

namespace pm::cli {

namespace {

int parse_label(const std::string& text, const std::string& option) {
  int v = 0;
  auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc() || ptr != text.data() + text.size() || text.empty() || v < 0)
    throw UsageError(option + ": expected a positive label number, got '" + text + "'");
  if (v == 0) throw UsageError(option + ": label 0 is the background, not an organ");
  return v;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep)) parts.push_back(item);
  return parts;
}

}  // namespace

std::vector<Organ> parse_organs(const std::string& label, const std::string& labels) {
  if (!label.empty() && !labels.empty()) throw UsageError("give either --label or --labels, not both");
  if (label.empty() && labels.empty()) throw UsageError("missing --label N or --labels name=N,...");
  std::vector<Organ> organs;
  if (!label.empty()) {
    Organ o;
    for (const auto& part : split(label, ',')) o.labels.push_back(parse_label(part, "--label"));
    o.name = "label";
    for (std::size_t k = 0; k < o.labels.size(); ++k) o.name.append(k ? "+" : "").append(std::to_string(o.labels[k]));
    organs.push_back(o);
    return organs;
  }
  std::set<std::string> names;
  for (const auto& part : split(labels, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos || eq == 0) throw UsageError("--labels: expected name=N, got '" + part + "'");
    Organ o{part.substr(0, eq), {parse_label(part.substr(eq + 1), "--labels")}};
    for (char c : o.name)
      if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-'))
        throw UsageError("--labels: organ names may use letters, digits, '_' and '-' only ('" + o.name + "')");
    if (!names.insert(o.name).second) throw UsageError("--labels: organ '" + o.name + "' given twice");
    organs.push_back(o);
  }
  return organs;
}

std::vector<recon::OrganRequest> parse_patient_organs(const std::string& labels) {
  std::vector<recon::OrganRequest> organs;
  for (const Organ& o : parse_organs("", labels)) {  // --labels gives each organ one label
    for (const recon::OrganRequest& other : organs)
      if (other.label == o.labels[0])
        throw UsageError("--labels: label " + std::to_string(o.labels[0]) + " given to '" + other.name + "' and '" +
                         o.name + "': the organs of one patient do not overlap");
    organs.push_back({o.name, o.labels[0]});
  }
  return organs;
}

}  // namespace pm::cli
