// The network's hot start (METHOD.md §1, §3, §8): a trained model file, the organ slots of its
// one-hot feature, and the prediction for one organ.
//
// A trained model is nn::save_model's file (architecture + weights, nn/model/model_file.h) with
// these info lines, checked on loading:
//   organs          comma-separated names; slot k is organs[k], slot organs.size() is "unknown"
//                   (config.num_organs == organs.size() + 1)
//   base            what the network's displacement is relative to (HotStartBase)
//   points          input points per organ (OrganInputOptions::points)
//   surface         the initial surface the input points are sampled on
//   template_level  finest icosphere level of the template (its num_levels from the config)
//   name, version, provenance   free text (provenance: the training command, seed, data; no times)
// The checksum is the file's Hash64 (common/hash.h), to cite the exact model in reports.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "autodiff/autodiff.h"
#include "common/file_io.h"
#include "nn/model/model.h"
#include "recon/organ_input.h"

namespace pm::recon {

// The shape the predicted displacement is added to (both are deformations of the sphere template,
// vertex for vertex):
//   sphere     the unit icosphere (the paper)
//   ellipsoid  the icosphere stretched along the principal axes of the input points
//              (ellipsoid_start, recon/template_start.h), the same start as the cold fit's
//   cast       that ellipsoid with each vertex moved along the ray from the input points'
//              centroid to the ray's last crossing of the initial surface (geo::last_crossings;
//              a vertex whose ray misses keeps its place): on the organ's surface wherever the
//              organ is star-shaped about its centroid (docs/training.md: 2.4-3x closer to the
//              truth than the output of the ellipsoid-base network bundled in sessions 7-9, on the
//              phantoms, 3-10x on real organs)
enum class HotStartBase { sphere, ellipsoid, cast };
const char* base_name(HotStartBase base);
HotStartBase parse_base(const std::string& text);  // InputError naming the text

struct TrainedModelInfo {
  std::vector<std::string> organs;  // names: [a-z0-9_-]+, unique, not "unknown"
  HotStartBase base = HotStartBase::sphere;
  int points = 2048;
  SurfaceMethod surface = default_fit_target;
  int template_level = 4;
  std::string name, version, provenance;
};

struct TrainedModel {
  std::unique_ptr<nn::Model<float>> model;
  std::vector<std::string> organs;
  std::string name, version, checksum, provenance;
  HotStartBase base = HotStartBase::sphere;
  int points = 2048;
  SurfaceMethod surface = default_fit_target;
  int template_level = 4;
  std::string path;

  // The input the model was trained on (points per organ, initial surface), with `seed`.
  OrganInputOptions input_options(std::uint64_t seed = 0) const;
};

// Writes `model` with `info` (atomically). Throws InputError on an invalid organ list or when
// the model's num_organs is not organs.size() + 1 or its template is not template_level's.
void save_trained_model(const std::string& path, nn::Model<float>& model, const TrainedModelInfo& info,
                        Overwrite overwrite = Overwrite::allow);

// Throws FileError naming the file when it is missing, damaged (checksum), not a model file, a
// model file without the trained-model info, or of another architecture (parameters that do not
// match the stored architecture).
TrainedModel load_trained_model(const std::string& path);

// The slot of `organ_name` (case-insensitive), the unknown slot for a name the model does not
// know (organ-agnostic mode).
int organ_slot(const TrainedModel& model, const std::string& organ_name);
inline int unknown_slot(const TrainedModel& model) { return static_cast<int>(model.organs.size()); }

// The base shape for `input_points` (#N x 3, canonical), #V x 3 in template order: sphere or
// ellipsoid (cast needs the surface: InputError).
geo::MatX3d base_vertices(HotStartBase base, const geo::MatX3d& sphere, const geo::MatX3d& input_points);
// Any base for one organ's input (cast: onto input.initial.mesh, in the canonical frame).
geo::MatX3d base_vertices(HotStartBase base, const geo::MatX3d& sphere, const OrganInput& input);
// `start` (#V x 3, canonical) cast from `origin` onto `surface` (canonical): see HotStartBase.
geo::MatX3d cast_onto(const geo::MatX3d& start, const geo::Mesh& surface, const Eigen::Vector3d& origin);

// One organ as a network batch (one cloud, organ slot `slot`).
nn::Batch organ_batch(const OrganInput& input, int slot);

// The predicted template vertices on `tape` (base + network output, #V x 3, canonical): the one
// path for training (stage 2 differentiates it) and inference.
ad::Tensor<float> predicted_vertices(nn::Model<float>& model, ad::Tape<float>& tape, const nn::Batch& batch,
                                     const nn::BatchStructure& structure, const geo::MatX3d& base);

// #V x 3 template vertices in the organ's canonical frame (input.frame): base + predicted
// displacement, forward only (no gradient recording), deterministic (same bytes whatever the
// thread count). `slot` in [0, unknown_slot(model)]; InputError otherwise.
geo::MatX3d predict_canonical(TrainedModel& model, const OrganInput& input, int slot);

}  // namespace pm::recon
