#include "nn/model/model.h"

#include "common/error.h"

namespace pm::nn {

template <class T>
Model<T>::Model(const ModelConfig& config, TemplateHierarchy hierarchy, std::uint64_t seed)
    : config_(config), hierarchy_(std::move(hierarchy)) {
  validate(config_);
  validate(hierarchy_);
  const int L = config_.num_levels();
  if (static_cast<int>(hierarchy_.levels.size()) != L)
    throw InputError("Model: the template has " + std::to_string(hierarchy_.levels.size()) + " levels, the config " +
                     std::to_string(L));
  Rng rng(seed);
  const int O = config_.num_organs, Cp = config_.point_width, Ct = config_.template_width;
  const EdgeConvOptions hidden{Activation::leaky_relu, Normalization::layer_norm, 1.0};
  point_ec1_ = EdgeConv<T>("point.ec1", 6 + O, Cp, rng, hidden);
  point_ec2_ = EdgeConv<T>("point.ec2", Cp, Cp, rng, hidden);
  template_ec_ = EdgeConv<T>("template.ec", 3 + O, Ct, rng, hidden);
  attention_ = CrossAttention<T>("attention", Ct, Cp + 3, Ct, config_.heads, rng);
  attention_norm_ = LayerNorm<T>("attention.norm", Ct);
  const std::vector<int>& W = config_.unet_widths;
  fuse_ec_ = EdgeConv<T>("fuse.ec", Ct, W[0], rng, hidden);
  for (int l = 0; l < L; ++l) {
    const std::string name = "unet.enc" + std::to_string(l);
    encoder_.emplace_back(name, l == 0 ? W[0] : W[l - 1], W[l], rng);
    encoder_norm_.emplace_back(name + ".norm", W[l]);
  }
  for (int l = 0; l + 1 < L; ++l) {
    const std::string name = "unet.dec" + std::to_string(l);
    decoder_.emplace_back(name, W[l + 1] + W[l], W[l], rng);
    decoder_norm_.emplace_back(name + ".norm", W[l]);
  }
  head_ = EdgeConv<T>("head", W[0], 3, rng, EdgeConvOptions{Activation::none, Normalization::none, config_.head_init_scale});
}

template <class T>
const TemplateStructure<T>& Model<T>::structure_for(int batch_size) {
  std::lock_guard<std::mutex> lock(cache_mutex_);
  if (static_cast<int>(cache_.size()) <= batch_size) cache_.resize(static_cast<std::size_t>(batch_size) + 1);
  auto& slot = cache_[static_cast<std::size_t>(batch_size)];
  if (!slot)
    slot = std::make_unique<TemplateStructure<T>>(
        template_structure<T>(hierarchy_, config_.sigma_factor, config_.gate, batch_size));
  return *slot;
}

template <class T>
ad::Tensor<T> Model<T>::vertex_conv(GeoConv<T>& conv, LayerNorm<T>& norm, const ad::Tensor<T>& x,
                                    const TemplateStructure<T>& ts, int level) {
  const ad::Tensor<T> y = config_.conv == VertexConv::geo
                              ? conv.forward(x, ts.mesh_self[level], std::span<const T>(ts.gates[level]))
                              : conv.forward_pointwise(x);
  return activate(norm.forward(y), Activation::leaky_relu);
}

template <class T>
ad::Tensor<T> Model<T>::forward(ad::Tape<T>& tape, const Batch& batch) {
  return forward(tape, batch, prepare_batch(batch, config_.k, config_.cells_per_axis));
}

template <class T>
ad::Tensor<T> Model<T>::forward(ad::Tape<T>& tape, const Batch& batch, const BatchStructure& s) {
  return run(tape, batch, s, false);
}

template <class T>
ad::Matrix<T> Model<T>::predict(const Batch& batch, const BatchStructure& s) {
  ad::Tape<T> tape;
  ad::NoGradGuard<T> no_grad(tape);
  return run(tape, batch, s, true).value();
}

template <class T>
ad::Tensor<T> Model<T>::run(ad::Tape<T>& tape, const Batch& batch, const BatchStructure& s, bool compact) {
  validate(batch, config_.num_organs);
  if (s.knn.num_nodes != batch.points.rows() || static_cast<int>(s.cell_offsets.size()) != batch.size() + 1)
    throw InputError("Model: the batch structure was prepared for another batch");
  const int B = batch.size(), V = template_vertices(), O = config_.num_organs, L = config_.num_levels();
  const TemplateStructure<T>& ts = structure_for(B);

  // Inputs (constants): points [p, n, one-hot], template [v, one-hot].
  ad::Matrix<T> point_in = ad::Matrix<T>::Zero(batch.points.rows(), 6 + O);
  for (int c = 0; c < B; ++c)
    for (int i = batch.cloud_offsets[c]; i < batch.cloud_offsets[c + 1]; ++i) {
      point_in.row(i).head(3) = batch.points.row(i).template cast<T>();
      point_in.row(i).segment(3, 3) = batch.normals.row(i).template cast<T>();
      point_in(i, 6 + batch.organ[c]) = T(1);
    }
  ad::Matrix<T> template_in = ad::Matrix<T>::Zero(static_cast<ad::Index>(B) * V, 3 + O);
  for (int c = 0; c < B; ++c) {
    template_in.block(static_cast<ad::Index>(c) * V, 0, V, 3) = hierarchy_.levels[0].V.template cast<T>();
    template_in.block(static_cast<ad::Index>(c) * V, 3 + batch.organ[c], V, 1).setOnes();
  }

  // predict(): at each stage's end the tape keeps just the tensors the later stages read
  // (Tape::compact), so the pass touches its largest stage's memory, not the sum of all.
  std::vector<ad::Tensor<T>> skips;
  const auto carry = [&](std::initializer_list<ad::Tensor<T>*> tensors) {
    if (!compact) return;
    std::vector<ad::Tensor<T>> live;
    for (ad::Tensor<T>* t : tensors) live.push_back(*t);
    live.insert(live.end(), skips.begin(), skips.end());
    const std::vector<ad::Tensor<T>> kept = tape.compact(live);
    std::size_t k = 0;
    for (ad::Tensor<T>* t : tensors) *t = kept[k++];
    for (ad::Tensor<T>& t : skips) t = kept[k++];
  };

  // Point branch and attention keys.
  ad::Tensor<T> p = point_ec1_.forward(tape.constant(point_in), s.knn);
  p = point_ec2_.forward(p, s.knn);
  const ad::Tensor<T> cells = ad::segment_max(p, s.cell_of_point, s.num_cells);
  ad::Tensor<T> keys = ad::concat_cols<T>({cells, tape.constant(s.cell_centres.template cast<T>())});
  carry({&keys});

  // Template branch, fusion.
  const ad::Tensor<T> q = template_ec_.forward(tape.constant(template_in), ts.mesh[0]);
  std::vector<int> q_offsets(static_cast<std::size_t>(B) + 1);
  for (int c = 0; c <= B; ++c) q_offsets[c] = c * V;
  const ad::Tensor<T> fused = attention_norm_.forward(q + attention_.forward(q, keys, q_offsets, s.cell_offsets));
  ad::Tensor<T> h = fuse_ec_.forward(fused, ts.mesh[0]);
  carry({&h});

  // U-Net.
  for (int l = 0; l < L; ++l) {
    if (l > 0) h = apply_level_map(h, ts.pool[l - 1], std::span<const T>(ts.pool_weight[l - 1]));
    h = vertex_conv(encoder_[l], encoder_norm_[l], h, ts, l);
    skips.push_back(h);
    carry({});
    h = skips.back();
  }
  for (int l = L - 2; l >= 0; --l) {
    h = apply_level_map(h, ts.unpool[l], std::span<const T>(ts.unpool_weight[l]));
    h = vertex_conv(decoder_[l], decoder_norm_[l], ad::concat_cols<T>({h, skips[l]}), ts, l);
    skips.resize(static_cast<std::size_t>(l));  // the levels above read skips[0..l-1] only
    carry({&h});
  }
  return head_.forward(h, ts.mesh[0]);
}

template <class T>
std::vector<ad::Parameter<T>*> Model<T>::parameters() {
  std::vector<ad::Parameter<T>*> out;
  auto add = [&](std::vector<ad::Parameter<T>*> ps) { out.insert(out.end(), ps.begin(), ps.end()); };
  add(point_ec1_.parameters());
  add(point_ec2_.parameters());
  add(template_ec_.parameters());
  add(attention_.parameters());
  add(attention_norm_.parameters());
  add(fuse_ec_.parameters());
  for (std::size_t l = 0; l < encoder_.size(); ++l) add(encoder_[l].parameters()), add(encoder_norm_[l].parameters());
  for (std::size_t l = 0; l < decoder_.size(); ++l) add(decoder_[l].parameters()), add(decoder_norm_[l].parameters());
  add(head_.parameters());
  return out;
}

template <class T>
std::size_t Model<T>::parameter_count() {
  std::size_t n = 0;
  for (auto* p : parameters()) n += static_cast<std::size_t>(p->value.size());
  return n;
}

template class Model<float>;
template class Model<double>;

}  // namespace pm::nn
