// The tape: an explicit, reusable record of the ops of one forward pass (STYLE.md habit 3).
//
// Nodes are recorded in creation order; backward() walks them in reverse, calling each node's
// backward function, which accumulates (+=) into its inputs' gradients. There is no global tape:
// each Tensor handle names its tape. One tape per thread; tapes are cheap to clear() and reuse,
// and a cleared tape keeps its node buffers, so an iteration with the same shapes as the previous
// one allocates nothing.
//
// Leaves that outlive tapes (network weights, vertex positions) are Parameters. tape.leaf(p)
// copies p.value onto the tape; backward() then adds the gradient into p.grad (gradients
// accumulate until zero_grad()), or leaves it on the tape when several tapes run in parallel over
// shared parameters (LeafGradients::keep_on_tape), for ad::DataParallel (data_parallel.h) to
// reduce in a fixed order. Accumulating into one Parameter from two tapes at once is a data race:
// backward() claims every parameter it accumulates into for the whole pass, and a second tape
// that finds a parameter claimed fails an internal assertion (InternalError) instead.
//
// How an op is written (see ops_*.cpp): push the node, compute its value, then record() it with a
// captureless backward function next to the derivative identity:
//
//   auto& n = t.push("exp", {a}, a.rows(), a.cols());
//   n.value = t.value(a).array().exp();
//   // d exp(a) = exp(a) da
//   return t.record(n, [](Tape<T>& t, const Node<T>& n) {
//     t.grad(n.in[0]).array() += n.grad.array() * n.value.array(); });
#pragma once

#include <array>
#include <atomic>
#include <deque>
#include <initializer_list>
#include <string>
#include <vector>

#include "autodiff/tensor.h"

namespace pm::ad {

template <class T> class Tape;
template <class T> struct Node;

template <class T>
using BackwardFn = void (*)(Tape<T>& tape, const Node<T>& node);

// Which tape is accumulating into a Parameter's gradient right now (none: nullptr). Copying or
// assigning a Parameter copies no claim.
class GradientClaim {
public:
  GradientClaim() = default;
  GradientClaim(const GradientClaim&) noexcept {}
  GradientClaim& operator=(const GradientClaim&) noexcept { return *this; }
  // True when the claim was free or already `owner`'s.
  bool acquire(const void* owner) noexcept {
    const void* expected = nullptr;
    return owner_.compare_exchange_strong(expected, owner) || expected == owner;
  }
  void release(const void* owner) noexcept {
    const void* expected = owner;
    owner_.compare_exchange_strong(expected, nullptr);
  }
  bool held() const noexcept { return owner_.load() != nullptr; }

private:
  std::atomic<const void*> owner_{nullptr};
};

// A long-lived leaf: its value is optimised, its gradient accumulated across backward passes.
template <class T>
struct Parameter {
  std::string name;
  Matrix<T> value;
  Matrix<T> grad;
  bool requires_grad = true;
  GradientClaim claim;  // held by the tape accumulating into grad (backward, accumulate mode)

  Parameter() = default;
  Parameter(std::string n, Matrix<T> v)
      : name(std::move(n)), value(std::move(v)), grad(Matrix<T>::Zero(value.rows(), value.cols())) {}
  void zero_grad() { grad.setZero(value.rows(), value.cols()); }
};

// One recorded op. `ints` slots are ranges in the tape's integer arena (index arrays, argmax).
template <class T>
struct Node {
  struct IntRange {
    std::size_t offset = 0, size = 0;
  };
  const char* op = "";
  Matrix<T> value;
  Matrix<T> grad;
  Matrix<T> saved;  // op-specific cache for backward (masks, norms, ...)
  std::array<int, 3> in{-1, -1, -1};
  std::array<double, 3> p{0, 0, 0};  // op-specific scalars
  std::array<IntRange, 2> ints{};
  BackwardFn<T> backward = nullptr;
  Parameter<T>* leaf = nullptr;
  bool needs_grad = false;
};

// A handle to a node of a tape. Cheap to copy; valid until the tape is cleared.
template <class T>
class Tensor {
public:
  Tensor() = default;
  Tensor(Tape<T>* tape, int id) : tape_(tape), id_(id) {}

  Tape<T>& tape() const { return *tape_; }
  int id() const { return id_; }
  bool valid() const { return tape_ != nullptr; }
  const Matrix<T>& value() const;
  const Matrix<T>& grad() const;
  Index rows() const { return value().rows(); }
  Index cols() const { return value().cols(); }
  std::string shape() const { return shape_string(rows(), cols()); }
  T item() const;  // the value of a 1 x 1 tensor

private:
  Tape<T>* tape_ = nullptr;
  int id_ = -1;
};

enum class LeafGradients { accumulate_into_parameters, keep_on_tape };

template <class T>
class Tape {
public:
  struct Options {
    // Check every op's output; the first NaN/Inf throws NonFiniteError naming the op.
    bool check_finite = false;
  };

  Tape() = default;
  explicit Tape(Options options) : options_(options) {}
  Tape(const Tape&) = delete;
  Tape& operator=(const Tape&) = delete;

  // Leaves and constants.
  Tensor<T> leaf(Parameter<T>& p);
  Tensor<T> constant(const Matrix<T>& value);
  Tensor<T> constant(Index rows, Index cols, T fill);
  Tensor<T> scalar(T value) { return constant(1, 1, value); }

  // Backward from a 1 x 1 loss (seed gradient 1).
  void backward(const Tensor<T>& loss, LeafGradients leaves = LeafGradients::accumulate_into_parameters);

  // Forgets all nodes but keeps their buffers for reuse.
  void clear();
  // Forward only (gradient recording off: InternalError otherwise): forgets every node but
  // `live`, whose values become the first nodes (constants), and returns their new handles in
  // the same order (a tensor given twice gets one node). Every other handle is stale afterwards,
  // as after clear(). A pass that compacts at its stage boundaries touches only its largest
  // stage's memory instead of the sum of all (nn::Model::forward).
  std::vector<Tensor<T>> compact(std::span<const Tensor<T>> live);
  std::size_t size() const { return used_; }

  bool grad_enabled() const { return grad_enabled_; }
  void set_grad_enabled(bool enabled) { grad_enabled_ = enabled; }
  const Options& options() const { return options_; }
  void set_options(Options options) { options_ = options; }

  // --- for op implementations ---
  Node<T>& push(const char* op, std::initializer_list<Tensor<T>> inputs, Index rows, Index cols);
  Node<T>& push(const char* op, std::span<const Tensor<T>> inputs, Index rows, Index cols);
  Tensor<T> record(Node<T>& node, BackwardFn<T> backward);

  Node<T>& node(int id) { return nodes_[static_cast<std::size_t>(id)]; }
  const Node<T>& node(int id) const { return nodes_[static_cast<std::size_t>(id)]; }
  const Matrix<T>& value(const Tensor<T>& t) const { return node(t.id()).value; }
  const Matrix<T>& value(int id) const { return node(id).value; }
  bool needs_grad(int id) const { return id >= 0 && node(id).needs_grad; }
  // The gradient buffer of input `id`; only valid inside backward for a node that needs grad.
  Matrix<T>& grad(int id) { return node(id).grad; }
  // nullptr when input `id` does not need a gradient.
  Matrix<T>* grad_if(int id) { return needs_grad(id) ? &node(id).grad : nullptr; }

  // Integer arena: copies `values` into slot `slot` of `node`.
  void store_ints(Node<T>& node, int slot, IndexSpan values);
  std::span<int> ints(const Node<T>& node, int slot);
  // Scratch buffers reused across calls (never hold them across ops).
  Matrix<T>& scratch() { return scratch_; }
  std::vector<int>& scratch_ints(int which) { return scratch_ints_[static_cast<std::size_t>(which)]; }

  // The tape whose tensor is `t`, checked to be this one.
  void check_same(const Tensor<T>& t, const char* op) const;

private:
  Options options_;
  std::deque<Node<T>> nodes_;  // deque: references stay valid as nodes are appended
  std::size_t used_ = 0;
  std::vector<int> ints_;
  std::size_t used_ints_ = 0;
  Matrix<T> scratch_;
  std::array<std::vector<int>, 2> scratch_ints_;
  bool grad_enabled_ = true;
};

// Disables gradient recording on a tape for the guard's scope (values are still computed).
template <class T>
class NoGradGuard {
public:
  explicit NoGradGuard(Tape<T>& tape) : tape_(tape), previous_(tape.grad_enabled()) { tape.set_grad_enabled(false); }
  ~NoGradGuard() { tape_.set_grad_enabled(previous_); }
  NoGradGuard(const NoGradGuard&) = delete;
  NoGradGuard& operator=(const NoGradGuard&) = delete;

private:
  Tape<T>& tape_;
  bool previous_;
};

template <class T>
const Matrix<T>& Tensor<T>::value() const { return tape_->node(id_).value; }
template <class T>
const Matrix<T>& Tensor<T>::grad() const { return tape_->node(id_).grad; }

}  // namespace pm::ad
