#include "recon/hot_start.h"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <sstream>

#include "common/error.h"
#include "common/hash.h"
#include "geometry/ray_cast.h"
#include "nn/model/model_file.h"
#include "recon/template_start.h"

namespace pm::recon {

namespace {

const char* surface_name(SurfaceMethod m) {
  return m == SurfaceMethod::marching_cubes ? "marching_cubes" : "slice_interpolation";
}

std::string lower(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

void check_organs(const std::vector<std::string>& organs) {
  if (organs.empty()) throw InputError("trained model: the organ list is empty");
  for (std::size_t i = 0; i < organs.size(); ++i) {
    const std::string& o = organs[i];
    const bool ok = !o.empty() && std::all_of(o.begin(), o.end(), [](char c) {
      return (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-';
    });
    if (!ok) throw InputError("trained model: organ name '" + o + "' is not [a-z0-9_-]+");
    if (o == "unknown") throw InputError("trained model: 'unknown' is the reserved slot, not an organ name");
    for (std::size_t j = 0; j < i; ++j)
      if (organs[j] == o) throw InputError("trained model: organ '" + o + "' appears twice");
  }
}

int template_vertices(int level) { return 10 * (1 << (2 * level)) + 2; }

int parse_int(const std::string& path, const std::string& key, const std::string& v) {
  int x = 0;
  const auto [end, ec] = std::from_chars(v.data(), v.data() + v.size(), x);
  if (ec != std::errc() || end != v.data() + v.size()) throw FileError(path, "model info " + key + "=" + v + " is not an integer");
  return x;
}

}  // namespace

const char* base_name(HotStartBase base) {
  switch (base) {
    case HotStartBase::sphere: return "sphere";
    case HotStartBase::ellipsoid: return "ellipsoid";
    case HotStartBase::cast: return "cast";
  }
  return "?";
}

HotStartBase parse_base(const std::string& text) {
  if (text == "sphere") return HotStartBase::sphere;
  if (text == "ellipsoid") return HotStartBase::ellipsoid;
  if (text == "cast") return HotStartBase::cast;
  throw InputError("hot-start base: expected sphere or ellipsoid, got '" + text + "'");
}

OrganInputOptions TrainedModel::input_options(std::uint64_t seed) const {
  OrganInputOptions o;
  o.surface.method = surface;
  o.points = points;
  o.seed = seed;
  return o;
}

void save_trained_model(const std::string& path, nn::Model<float>& model, const TrainedModelInfo& info,
                        Overwrite overwrite) {
  check_organs(info.organs);
  if (model.config().num_organs != static_cast<int>(info.organs.size()) + 1)
    throw InputError("trained model: the model has " + std::to_string(model.config().num_organs) +
                     " organ slots, the organ list needs " + std::to_string(info.organs.size() + 1));
  if (model.template_vertices() != template_vertices(info.template_level))
    throw InputError("trained model: the template is not icosphere level " + std::to_string(info.template_level));
  if (info.points < 1) throw InputError("trained model: points must be >= 1");
  std::string organs;
  for (const auto& o : info.organs) organs += (organs.empty() ? "" : ",") + o;
  const nn::ModelInfo lines = {{"organs", organs},
                               {"base", base_name(info.base)},
                               {"points", std::to_string(info.points)},
                               {"surface", surface_name(info.surface)},
                               {"template_level", std::to_string(info.template_level)},
                               {"name", info.name},
                               {"version", info.version},
                               {"provenance", info.provenance}};
  nn::save_model(path, model, lines, overwrite);
}

TrainedModel load_trained_model(const std::string& path) {
  const Bytes bytes = read_file(path);  // FileError when missing
  TrainedModel out;
  out.path = path;
  Hash64 h;
  h.add_raw(bytes.data(), bytes.size());
  out.checksum = h.hex();
  const nn::ModelConfig config = nn::read_model_config(path);  // damaged / foreign: FileError
  const nn::ModelInfo info = nn::read_model_info(path);
  auto get = [&](const std::string& key) -> const std::string& {
    for (const auto& [k, v] : info)
      if (k == key) return v;
    throw FileError(path, "not a trained pelvimesh model (no '" + key + "' in its info)");
  };
  std::stringstream organs(get("organs"));
  for (std::string o; std::getline(organs, o, ',');) out.organs.push_back(o);
  try {
    check_organs(out.organs);
    out.base = parse_base(get("base"));
  } catch (const FileError&) {
    throw;
  } catch (const InputError& e) {
    throw FileError(path, e.what());
  }
  const std::string& surface = get("surface");
  if (surface == "marching_cubes") out.surface = SurfaceMethod::marching_cubes;
  else if (surface == "slice_interpolation") out.surface = SurfaceMethod::slice_interpolation;
  else throw FileError(path, "model info surface=" + surface + " is unknown");
  out.points = parse_int(path, "points", get("points"));
  out.template_level = parse_int(path, "template_level", get("template_level"));
  if (out.points < 1) throw FileError(path, "model info points must be >= 1");
  if (out.template_level < 1 || out.template_level > 6) throw FileError(path, "model info template_level must be 1..6");
  out.name = get("name");
  out.version = get("version");
  out.provenance = get("provenance");
  if (config.num_organs != static_cast<int>(out.organs.size()) + 1)
    throw FileError(path, "the architecture has " + std::to_string(config.num_organs) + " organ slots for " +
                              std::to_string(out.organs.size()) + " organs (+ unknown)");
  if (config.num_levels() > out.template_level + 1)
    throw FileError(path, "the architecture has more U-Net levels than the template");
  out.model = std::make_unique<nn::Model<float>>(config, nn::icosphere_template(out.template_level, config.num_levels()));
  nn::load_model_weights(path, *out.model);  // another set of parameters: FileError
  return out;
}

int organ_slot(const TrainedModel& model, const std::string& organ_name) {
  const std::string name = lower(organ_name);
  for (std::size_t k = 0; k < model.organs.size(); ++k)
    if (model.organs[k] == name) return static_cast<int>(k);
  return unknown_slot(model);
}

geo::MatX3d base_vertices(HotStartBase base, const geo::MatX3d& sphere, const geo::MatX3d& input_points) {
  if (base == HotStartBase::cast) throw InputError("hot start: the cast base needs the organ's initial surface");
  return base == HotStartBase::sphere ? sphere : ellipsoid_start(sphere, input_points);
}

geo::MatX3d cast_onto(const geo::MatX3d& start, const geo::Mesh& surface, const Eigen::Vector3d& origin) {
  const geo::MatX3d directions = start.rowwise() - origin.transpose();
  const std::vector<double> t = geo::last_crossings(surface, origin, directions);
  geo::MatX3d out = start;
  for (Eigen::Index i = 0; i < out.rows(); ++i)
    if (t[static_cast<std::size_t>(i)] > 0)
      out.row(i) = origin.transpose() + t[static_cast<std::size_t>(i)] * directions.row(i).normalized();
  return out;
}

geo::MatX3d base_vertices(HotStartBase base, const geo::MatX3d& sphere, const OrganInput& input) {
  if (base != HotStartBase::cast) return base_vertices(base, sphere, input.points);
  const geo::Mesh initial{input.frame.to_canonical(input.initial.mesh.V), input.initial.mesh.F};
  const Eigen::Vector3d centroid = input.points.colwise().mean().transpose();
  return cast_onto(ellipsoid_start(sphere, input.points), initial, centroid);
}

nn::Batch organ_batch(const OrganInput& input, int slot) {
  nn::Batch b;
  b.points = input.points;
  b.normals = input.normals;
  b.cloud_offsets = {0, static_cast<int>(input.points.rows())};
  b.organ = {slot};
  return b;
}

ad::Tensor<float> predicted_vertices(nn::Model<float>& model, ad::Tape<float>& tape, const nn::Batch& batch,
                                     const nn::BatchStructure& structure, const geo::MatX3d& base) {
  const ad::Tensor<float> d = model.forward(tape, batch, structure);
  if (d.rows() != base.rows()) ad::throw_shape_error("predicted_vertices", "base " + std::to_string(base.rows()) + " rows, output " + d.shape());
  return ad::add(tape.constant(base.cast<float>()), d);
}

geo::MatX3d predict_canonical(TrainedModel& model, const OrganInput& input, int slot) {
  if (slot < 0 || slot > unknown_slot(model))
    throw InputError("hot start: organ slot " + std::to_string(slot) + " outside 0.." + std::to_string(unknown_slot(model)));
  if (input.points.rows() < 1) throw InputError("hot start: the organ input has no points");
  nn::Model<float>& net = *model.model;
  const nn::Batch batch = organ_batch(input, slot);
  const nn::BatchStructure structure = nn::prepare_batch(batch, net.config().k, net.config().cells_per_axis);
  const geo::MatX3d base = base_vertices(model.base, net.hierarchy().levels.front().V, input);
  const ad::Matrix<float> d = net.predict(batch, structure);
  if (d.rows() != base.rows()) ad::throw_shape_error("predict_canonical", "base " + std::to_string(base.rows()) + " rows, output " + std::to_string(d.rows()));
  // predicted_vertices' sum, in the same float arithmetic (one add per coordinate).
  return (base.cast<float>() + d).cast<double>();
}

}  // namespace pm::recon
