#include "recon/reconstruct_report.h"

#include <sstream>

#include "recon/organ_summary.h"

namespace pm::recon {

namespace {

Json organ_json(const OrganReconstruction& o, const std::string& output) {
  Json j = Json::object();
  j["organ"] = o.name;
  j["label"] = o.label;
  j["model_slot"] = o.slot;
  j["organ_known_to_model"] = o.known;
  j["output"] = output;
  j["surface"] = to_json(surface_facts(o.fit.mesh, o.input.initial.mask));
  j["iterations"] = o.fit.iterations_run;
  j["retried_below_dsc"] = to_json(o.fit.retry);  // the extended run's own retry (FitOptions::min_native_dsc)
  j["schedule"] = schedule_name(o.schedule);
  j["start_distance_mm"] = o.start_distance_mm;
  j["start_hd95_mm"] = o.start_hd95_mm;
  j["far_start_mm"] = o.far_start_mm;
  j["far_start_hd95_mm"] = o.far_start_hd95_mm;
  j["hot_native_dsc"] = o.hot_native_dsc;  // 0: not measured (the start was far, or no extension possible)
  j["hot_folded_pairs"] = o.hot_folded_pairs;
  j["extended_by"] = extended_by_name(o.extended_by);
  if (o.cold_fallback.ran) {
    Json c = Json::object();
    c["extended_native_dsc"] = o.cold_fallback.extended_native_dsc;
    c["cold_native_dsc"] = o.cold_fallback.cold_native_dsc;
    c["kept"] = o.cold_fallback.kept;
    j["cold_fallback"] = c;
  } else {
    j["cold_fallback"] = Json();
  }
  j["final_loss"] = o.fit.final_terms.total;
  j["final_chamfer"] = o.fit.final_terms.chamfer;
  j["self_intersections_fitted"] = o.fit.self_intersections_fitted;
  j["untangle_events"] = o.fit.untangle_events;
  j["polished"] = o.fit.polished;
  Json seconds = Json::object();
  seconds["input"] = o.seconds_input;
  seconds["network"] = o.seconds_network;
  seconds["start_distance"] = o.seconds_start;
  seconds["refinement"] = o.seconds_refine;
  seconds["checks"] = o.seconds_checks;
  j["seconds"] = seconds;
  Json warnings = Json::array();
  for (const auto& w : o.input.initial.warnings) warnings.push_back(w);
  j["warnings"] = warnings;
  return j;
}

}  // namespace

Json reconstruction_json(const Reconstruction& r, const TrainedModel& model, const std::string& input,
                         const std::vector<std::string>& outputs, const ReconstructTimes& times) {
  Json j = Json::object();
  j["input"] = input;
  Json m = Json::object();
  m["name"] = model.name;
  m["version"] = model.version;
  m["checksum"] = model.checksum;
  m["file"] = model.path;
  m["base"] = base_name(model.base);
  Json organs = Json::array();
  for (const auto& o : model.organs) organs.push_back(o);
  m["organs"] = organs;
  j["model"] = m;
  j["fe_ready"] = r.fe_ready();
  Json list = Json::array();
  for (std::size_t k = 0; k < r.organs.size(); ++k) list.push_back(organ_json(r.organs[k], k < outputs.size() ? outputs[k] : ""));
  j["organs"] = list;
  Json contacts = Json::array();
  for (const auto& c : r.contacts) {
    Json cj = Json::object();
    cj["organs"] = Json::array({r.organs[static_cast<std::size_t>(c.a)].name, r.organs[static_cast<std::size_t>(c.b)].name});
    cj["crossing_pairs_after_refinement"] = c.crossing_pairs_refined;
    cj["crossing_pairs"] = c.crossing_pairs;
    cj["vertices_moved_by_repair"] = c.vertices_moved;
    cj["max_repair_mm"] = c.max_repair_mm;
    cj["contained"] = c.contained;
    contacts.push_back(cj);
  }
  j["contacts"] = contacts;
  Json seconds = Json::object();
  seconds["read"] = times.read;
  seconds["contacts"] = r.seconds_contacts;
  seconds["tets"] = times.tets;
  j["seconds"] = seconds;
  return j;
}

std::string convergence_csv(const Reconstruction& r) {
  std::string csv = convergence_csv_header();
  for (const auto& o : r.organs) csv += convergence_csv_rows(o.name, o.fit.log);
  return csv;
}

std::vector<std::string> reconstruction_warnings(const Reconstruction& r) {
  std::vector<std::string> out;
  for (const auto& o : r.organs) {
    for (const auto& w : o.input.initial.warnings) out.push_back(o.name + ": " + w);
    if (!o.known) out.push_back(o.name + ": not an organ the model was trained on; its organ-agnostic mode was used");
    if (o.fit.untangle_events > 0)
      out.push_back(o.name + ": the refinement folded the surface; " + std::to_string(o.fit.self_intersections_fitted) +
                    " self-intersecting face pairs untangled");
    if (!o.report.fe_ready()) out.push_back(o.name + ": the result is not FE-ready: " + o.report.summary());
  }
  for (const auto& c : r.contacts) {
    const std::string pair = r.organs[static_cast<std::size_t>(c.a)].name + " and " + r.organs[static_cast<std::size_t>(c.b)].name;
    if (c.contained) out.push_back(pair + ": one organ lies inside the other");
    else if (c.crossing_pairs > 0)
      out.push_back(pair + ": " + std::to_string(c.crossing_pairs) + " triangle pairs still cross after the repair");
    else if (c.crossing_pairs_refined > 0)
      out.push_back(pair + ": " + std::to_string(c.crossing_pairs_refined) + " crossing triangle pairs repaired (" +
                    std::to_string(c.vertices_moved) + " vertices moved, at most " + std::to_string(c.max_repair_mm) + " mm)");
  }
  return out;
}

}  // namespace pm::recon
