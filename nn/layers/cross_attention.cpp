#include "nn/layers/cross_attention.h"

#include <cmath>

#include "common/error.h"
#include "nn/layers/row_softmax.h"

namespace pm::nn {

namespace {

void check_offsets(const char* what, std::span<const int> offsets, ad::Index rows) {
  if (offsets.empty() || offsets.front() != 0 || offsets.back() != rows)
    throw InputError(std::string("CrossAttention: ") + what + " offsets must run from 0 to " + std::to_string(rows));
  for (std::size_t s = 0; s + 1 < offsets.size(); ++s)
    if (offsets[s + 1] < offsets[s]) throw InputError(std::string("CrossAttention: ") + what + " offsets decrease");
}

}  // namespace

template <class T>
CrossAttention<T>::CrossAttention(const std::string& name, int query_dim, int key_dim, int model_dim, int heads, Rng& rng)
    : heads_(heads) {
  if (heads < 1 || model_dim % heads != 0)
    throw InputError("CrossAttention " + name + ": model_dim " + std::to_string(model_dim) + " is not a multiple of " +
                     std::to_string(heads) + " heads");
  head_dim_ = model_dim / heads;
  wq_ = Linear<T>(name + ".q", query_dim, model_dim, rng);
  wk_ = Linear<T>(name + ".k", key_dim, model_dim, rng);
  wv_ = Linear<T>(name + ".v", key_dim, model_dim, rng);
  wo_ = Linear<T>(name + ".o", model_dim, model_dim, rng);
}

template <class T>
ad::Tensor<T> CrossAttention<T>::forward(const ad::Tensor<T>& q, const ad::Tensor<T>& kv, std::span<const int> q_offsets,
                                         std::span<const int> kv_offsets) {
  check_offsets("query", q_offsets, q.rows());
  check_offsets("key", kv_offsets, kv.rows());
  if (q_offsets.size() != kv_offsets.size()) throw InputError("CrossAttention: query and key segment counts differ");
  ad::Tape<T>& t = q.tape();
  // The 1/sqrt(head_dim) score scale is applied once to the queries rather than to every score.
  const T scale = T(1) / std::sqrt(static_cast<T>(head_dim_));
  const ad::Tensor<T> Q = wq_.forward(q) * scale, K = wk_.forward(kv), V = wv_.forward(kv);
  std::vector<ad::Tensor<T>> segments;
  for (std::size_t s = 0; s + 1 < q_offsets.size(); ++s) {
    const int q0 = q_offsets[s], nq = q_offsets[s + 1] - q0;
    const int k0 = kv_offsets[s], nk = kv_offsets[s + 1] - k0;
    if (nq == 0) continue;
    if (nk == 0) {
      segments.push_back(t.constant(nq, heads_ * head_dim_, T(0)));
      continue;
    }
    auto rows = [](const ad::Tensor<T>& x, int begin, int count) {
      return begin == 0 && count == x.rows() ? x : ad::slice_rows(x, begin, count);
    };
    const ad::Tensor<T> Qs = rows(Q, q0, nq), Ks = rows(K, k0, nk), Vs = rows(V, k0, nk);
    std::vector<ad::Tensor<T>> heads;
    for (int h = 0; h < heads_; ++h) {
      const int c0 = h * head_dim_;
      const ad::Tensor<T> Qh = heads_ == 1 ? Qs : ad::slice_cols(Qs, c0, head_dim_);
      const ad::Tensor<T> Kh = heads_ == 1 ? Ks : ad::slice_cols(Ks, c0, head_dim_);
      const ad::Tensor<T> Vh = heads_ == 1 ? Vs : ad::slice_cols(Vs, c0, head_dim_);
      const ad::Tensor<T> scores = ad::matmul(Qh, Kh, ad::Op::none, ad::Op::transpose);  // nq x nk
      heads.push_back(ad::matmul(row_softmax(scores), Vh));                                // nq x head_dim
    }
    segments.push_back(heads_ == 1 ? heads.front() : ad::concat_cols(heads));
  }
  if (segments.empty()) return wo_.forward(t.constant(0, heads_ * head_dim_, T(0)));
  const ad::Tensor<T> mixed = segments.size() == 1 ? segments.front() : ad::concat_rows(segments);
  return wo_.forward(mixed);
}

template <class T>
std::vector<ad::Parameter<T>*> CrossAttention<T>::parameters() {
  std::vector<ad::Parameter<T>*> out;
  for (Linear<T>* l : {&wq_, &wk_, &wv_, &wo_})
    for (auto* p : l->parameters()) out.push_back(p);
  return out;
}

template class CrossAttention<float>;
template class CrossAttention<double>;

}  // namespace pm::nn
