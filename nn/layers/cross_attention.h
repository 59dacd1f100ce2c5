// Multi-head cross-attention (Vaswani et al. 2017), segment-aware: queries of segment s attend
// only to the keys of segment s (each template of a batch to its own cloud).
//
//   q #Nq x query_dim, rows of segment s = [q_offsets[s], q_offsets[s+1])   (contiguous)
//   kv #Nk x key_dim, rows of segment s = [kv_offsets[s], kv_offsets[s+1])
//   Q = q Wq + bq, K = kv Wk + bk, V = kv Wv + bv   (model_dim = heads x head_dim)
//   head h of segment s: softmax_rows(Q_sh K_sh^T / sqrt(head_dim)) V_sh
//   out = concat_heads Wo + bo, #Nq x model_dim
// A segment without keys gives out = bo for its queries. The row softmax is nn::row_softmax.
// Initialisation: the four projections as in linear.h. Parameters "<name>.{q,k,v,o}.*".
// Throws InputError when the offsets do not cover the rows or their segment counts differ.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "nn/layers/linear.h"

namespace pm::nn {

template <class T>
class CrossAttention {
public:
  CrossAttention() = default;
  CrossAttention(const std::string& name, int query_dim, int key_dim, int model_dim, int heads, Rng& rng);

  ad::Tensor<T> forward(const ad::Tensor<T>& q, const ad::Tensor<T>& kv, std::span<const int> q_offsets,
                        std::span<const int> kv_offsets);
  std::vector<ad::Parameter<T>*> parameters();
  int heads() const { return heads_; }

private:
  int heads_ = 1, head_dim_ = 1;
  Linear<T> wq_, wk_, wv_, wo_;
};

}  // namespace pm::nn
