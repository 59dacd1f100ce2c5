#include "autodiff/tape.h"

#include <algorithm>
#include <cmath>

#include "common/error.h"

namespace pm::ad {

void throw_shape_error(const char* op, const std::string& what) {
  throw ShapeError(std::string(op) + ": " + what);
}

template <class T>
T Tensor<T>::item() const {
  const auto& v = value();
  if (v.rows() != 1 || v.cols() != 1) throw_shape_error("item", "expected a 1x1 tensor, got " + shape());
  return v(0, 0);
}

template <class T>
Node<T>& Tape<T>::push(const char* op, std::initializer_list<Tensor<T>> inputs, Index rows, Index cols) {
  return push(op, std::span<const Tensor<T>>(inputs.begin(), inputs.size()), rows, cols);
}

template <class T>
Node<T>& Tape<T>::push(const char* op, std::span<const Tensor<T>> inputs, Index rows, Index cols) {
  if (used_ == nodes_.size()) nodes_.emplace_back();
  Node<T>& n = nodes_[used_];
  n.op = op;
  n.in = {-1, -1, -1};
  n.p = {0, 0, 0};
  n.ints = {};
  n.backward = nullptr;
  n.leaf = nullptr;
  n.needs_grad = false;
  for (std::size_t k = 0; k < inputs.size(); ++k) {
    check_same(inputs[k], op);
    if (k < 3) n.in[k] = inputs[k].id();
    n.needs_grad = n.needs_grad || node(inputs[k].id()).needs_grad;
  }
  n.needs_grad = n.needs_grad && grad_enabled_;
  n.value.resize(rows, cols);
  ++used_;
  return n;
}

template <class T>
Tensor<T> Tape<T>::record(Node<T>& n, BackwardFn<T> backward) {
  if (n.needs_grad) n.backward = backward;
  const int id = static_cast<int>(&n == &nodes_[used_ - 1] ? used_ - 1 : -1);
  PELVIMESH_ASSERT(id >= 0);  // record() must follow its own push()
  if (options_.check_finite && !n.value.allFinite()) {
    Index r = 0, c = 0;
    for (Index i = 0; i < n.value.size(); ++i)
      if (!std::isfinite(n.value.data()[i])) {
        r = i / n.value.cols();
        c = i % n.value.cols();
        break;
      }
    throw NonFiniteError(std::string("op '") + n.op + "' (node " + std::to_string(id) +
                         ") produced a non-finite value at row " + std::to_string(r) + ", column " +
                         std::to_string(c));
  }
  return Tensor<T>(this, id);
}

template <class T>
Tensor<T> Tape<T>::leaf(Parameter<T>& p) {
  Node<T>& n = push("leaf", {}, p.value.rows(), p.value.cols());
  n.value = p.value;
  n.leaf = &p;
  n.needs_grad = p.requires_grad && grad_enabled_;
  return record(n, nullptr);
}

template <class T>
Tensor<T> Tape<T>::constant(const Matrix<T>& value) {
  Node<T>& n = push("constant", {}, value.rows(), value.cols());
  n.value = value;
  return record(n, nullptr);
}

template <class T>
Tensor<T> Tape<T>::constant(Index rows, Index cols, T fill) {
  Node<T>& n = push("constant", {}, rows, cols);
  n.value.setConstant(fill);
  return record(n, nullptr);
}

template <class T>
void Tape<T>::backward(const Tensor<T>& loss, LeafGradients leaves) {
  check_same(loss, "backward");
  const auto& lv = value(loss);
  if (lv.rows() != 1 || lv.cols() != 1)
    throw_shape_error("backward", "the loss must be 1x1, got " + loss.shape());
  const std::size_t last = static_cast<std::size_t>(loss.id());
  Node<T>& root = nodes_[last];
  const bool accumulate = leaves == LeafGradients::accumulate_into_parameters && root.needs_grad;
  // Claim the parameters for the whole pass (released on every exit), so that two tapes
  // accumulating into one parameter at once are caught whenever their passes overlap.
  struct Claims {
    Tape<T>& tape;
    std::size_t last;
    bool active;
    ~Claims() {
      if (!active) return;
      for (std::size_t i = 0; i <= last; ++i)
        if (Node<T>& n = tape.nodes_[i]; n.leaf && n.needs_grad) n.leaf->claim.release(&tape);
    }
  } claims{*this, last, accumulate};
  for (std::size_t i = 0; i <= last; ++i) {
    Node<T>& n = nodes_[i];
    if (n.needs_grad) n.grad.setZero(n.value.rows(), n.value.cols());
    if (accumulate && n.leaf && n.needs_grad && !n.leaf->claim.acquire(this)) {
      claims.last = i == 0 ? 0 : i - 1;  // release only what this pass claimed
      claims.active = i > 0;
      assertion_failed(("another tape is accumulating into parameter '" + n.leaf->name +
                        "' at the same time; run parallel passes with LeafGradients::keep_on_tape and reduce "
                        "them with ad::DataParallel").c_str(),
                       __FILE__, __LINE__);
    }
  }
  if (!root.needs_grad) return;  // nothing on the tape depends on a parameter
  root.grad.setOnes();
  for (std::size_t i = last + 1; i-- > 0;) {
    const Node<T>& n = nodes_[i];
    if (n.needs_grad && n.backward) n.backward(*this, n);
  }
  if (accumulate) {
    for (std::size_t i = 0; i <= last; ++i) {
      Node<T>& n = nodes_[i];
      if (n.leaf && n.needs_grad) {
        Parameter<T>& p = *n.leaf;
        if (p.grad.rows() != n.grad.rows() || p.grad.cols() != n.grad.cols()) p.zero_grad();
        p.grad += n.grad;
      }
    }
  }
}

template <class T>
void Tape<T>::clear() {
  used_ = 0;
  used_ints_ = 0;
}

template <class T>
std::vector<Tensor<T>> Tape<T>::compact(std::span<const Tensor<T>> live) {
  PELVIMESH_ASSERT(!grad_enabled_);  // a backward pass would need the forgotten nodes
  std::vector<int> kept;             // old ids, in the order of their new nodes
  std::vector<int> slot(live.size());
  for (std::size_t k = 0; k < live.size(); ++k) {
    check_same(live[k], "compact");
    const auto seen = std::find(kept.begin(), kept.end(), live[k].id());
    slot[k] = static_cast<int>(seen - kept.begin());
    if (seen == kept.end()) kept.push_back(live[k].id());
  }
  std::vector<Matrix<T>> values(kept.size());
  for (std::size_t k = 0; k < kept.size(); ++k) values[k].swap(node(kept[k]).value);
  clear();
  for (std::size_t k = 0; k < kept.size(); ++k) {
    Node<T>& n = push("constant", {}, 0, 0);
    n.value.swap(values[k]);  // the node's old buffer goes back to the allocator with `values`
    record(n, nullptr);
  }
  std::vector<Tensor<T>> out;
  out.reserve(live.size());
  for (int s : slot) out.emplace_back(this, s);
  return out;
}

template <class T>
void Tape<T>::store_ints(Node<T>& n, int slot, IndexSpan values) {
  if (used_ints_ + values.size() > ints_.size()) ints_.resize(std::max(2 * ints_.size(), used_ints_ + values.size()));
  std::copy(values.begin(), values.end(), ints_.begin() + static_cast<std::ptrdiff_t>(used_ints_));
  n.ints[static_cast<std::size_t>(slot)] = {used_ints_, values.size()};
  used_ints_ += values.size();
}

template <class T>
std::span<int> Tape<T>::ints(const Node<T>& n, int slot) {
  const auto& r = n.ints[static_cast<std::size_t>(slot)];
  return {ints_.data() + r.offset, r.size};
}

template <class T>
void Tape<T>::check_same(const Tensor<T>& t, const char* op) const {
  if (!t.valid()) throw_shape_error(op, "uninitialised tensor");
  if (&t.tape() != this) throw_shape_error(op, "operands live on different tapes");
  if (static_cast<std::size_t>(t.id()) >= used_)
    throw_shape_error(op, "tensor from before the tape was cleared");
}

template class Tensor<float>;
template class Tensor<double>;
template class Tape<float>;
template class Tape<double>;

}  // namespace pm::ad
