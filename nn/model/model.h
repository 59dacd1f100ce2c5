// The paper's network (§2.3, Fig. 2; METHOD.md §3): point cloud + organ -> displacement of every
// vertex of the spherical template.
//
//   1. graphs      k-NN graph of the points (per cloud); the template's mesh edges per level
//   2. features    points [p, n, one-hot] -> EdgeConv -> EdgeConv (k-NN), point_width
//                  template [v, one-hot]  -> EdgeConv (mesh, finest level), template_width
//      fusion      multi-head cross-attention, template features as queries, the point
//                  features max-pooled into occupied grid cells (+ cell centre) as keys/values,
//                  each template attending to its own cloud; residual + LayerNorm; EdgeConv
//   3. U-Net       per level: GeoConv (or the pointwise "1DConv" ablation) -> LayerNorm ->
//                  leaky ReLU; encoder finest -> coarsest with mean pooling over one-rings,
//                  decoder back with mean unpooling over parents, skip concatenation
//   4. head        EdgeConv (mesh, no activation) -> 3-vector per template vertex
//
// forward() returns B*V x 3 displacements (template copies in batch order, V = finest level).
// Parameters are named by layer ("point.ec1.weight", "unet.enc0.weight", ...), registered in a
// fixed order by parameters(). The model owns them and is neither copyable nor movable, so the
// pointers an optimiser holds stay valid. Initialisation: per layer (linear.h, edge_conv.h,
// layer_norm.h), all drawn from one Rng seeded by `seed` in registration order.
// forward() may run concurrently on several threads, each with its own tape (data-parallel
// training with ad::DataParallel, autodiff/data_parallel.h): it only reads the weights, and the
// per-batch-size template structure cache is guarded by a mutex.
#pragma once

#include <memory>
#include <mutex>
#include <vector>

#include "nn/layers/cross_attention.h"
#include "nn/layers/edge_conv.h"
#include "nn/layers/geo_conv.h"
#include "nn/model/model_config.h"
#include "nn/model/point_batch.h"
#include "nn/model/template_hierarchy.h"

namespace pm::nn {

template <class T>
class Model {
public:
  // Throws InputError when the hierarchy's level count differs from config.num_levels().
  Model(const ModelConfig& config, TemplateHierarchy hierarchy, std::uint64_t seed = 1);
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;

  // `structure` from prepare_batch(batch, config().k, config().cells_per_axis).
  ad::Tensor<T> forward(ad::Tape<T>& tape, const Batch& batch, const BatchStructure& structure);
  ad::Tensor<T> forward(ad::Tape<T>& tape, const Batch& batch);
  // forward()'s values without recording gradients (inference), on a tape of its own that keeps
  // only what later stages read at each stage's end (ad::Tape::compact): the same bytes as
  // forward(), touching ~1/5 of its memory (docs/reconstruct.md: first-touch page faults were
  // most of a first pass's time).
  ad::Matrix<T> predict(const Batch& batch, const BatchStructure& structure);

  std::vector<ad::Parameter<T>*> parameters();
  std::size_t parameter_count();
  const ModelConfig& config() const { return config_; }
  const TemplateHierarchy& hierarchy() const { return hierarchy_; }
  int template_vertices() const { return static_cast<int>(hierarchy_.levels.front().V.rows()); }

private:
  ad::Tensor<T> run(ad::Tape<T>& tape, const Batch& batch, const BatchStructure& structure, bool compact);
  const TemplateStructure<T>& structure_for(int batch_size);
  ad::Tensor<T> vertex_conv(GeoConv<T>& conv, LayerNorm<T>& norm, const ad::Tensor<T>& x,
                            const TemplateStructure<T>& ts, int level);

  ModelConfig config_;
  TemplateHierarchy hierarchy_;
  EdgeConv<T> point_ec1_, point_ec2_, template_ec_, fuse_ec_, head_;
  CrossAttention<T> attention_;
  LayerNorm<T> attention_norm_;
  std::vector<GeoConv<T>> encoder_, decoder_;  // encoder: one per level; decoder: levels - 1
  std::vector<LayerNorm<T>> encoder_norm_, decoder_norm_;
  std::vector<std::unique_ptr<TemplateStructure<T>>> cache_;  // by batch size
  std::mutex cache_mutex_;
};

}  // namespace pm::nn
