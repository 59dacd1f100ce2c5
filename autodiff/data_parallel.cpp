#include "autodiff/data_parallel.h"

#include "common/error.h"
#include "common/parallel.h"

namespace pm::ad {

template <class T>
DataParallel<T>::DataParallel(std::vector<Parameter<T>*> params, typename Tape<T>::Options tape_options)
    : params_(std::move(params)), tape_options_(tape_options) {
  for (std::size_t k = 0; k < params_.size(); ++k) {
    PELVIMESH_ASSERT(params_[k] != nullptr);
    const bool inserted = index_.emplace(params_[k], static_cast<int>(k)).second;
    PELVIMESH_ASSERT(inserted);  // each parameter once
  }
}

template <class T>
Tape<T>& DataParallel<T>::acquire() {
  std::lock_guard<std::mutex> lock(mutex_);
  if (free_.empty()) {
    tapes_.push_back(std::make_unique<Tape<T>>(tape_options_));
    return *tapes_.back();
  }
  Tape<T>* t = free_.back();
  free_.pop_back();
  return *t;
}

template <class T>
void DataParallel<T>::release(Tape<T>& tape) {
  std::lock_guard<std::mutex> lock(mutex_);
  free_.push_back(&tape);
}

template <class T>
std::vector<double> DataParallel<T>::accumulate(int n, const Pass& pass) {
  PELVIMESH_ASSERT(n >= 0);
  std::vector<double> losses(static_cast<std::size_t>(n), 0.0);
  if (slots_.size() < static_cast<std::size_t>(n)) {
    slots_.resize(static_cast<std::size_t>(n));
    touched_.resize(static_cast<std::size_t>(n));
  }
  pm::parallel_for(n, 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t s = begin; s < end; ++s) {
      Tape<T>& tape = acquire();
      struct Release {
        DataParallel& dp;
        Tape<T>& tape;
        ~Release() { dp.release(tape); }
      } release_on_exit{*this, tape};
      tape.clear();
      const Tensor<T> loss = pass(tape, static_cast<int>(s));
      losses[static_cast<std::size_t>(s)] = static_cast<double>(loss.item());
      tape.backward(loss, LeafGradients::keep_on_tape);
      auto& slot = slots_[static_cast<std::size_t>(s)];
      auto& touched = touched_[static_cast<std::size_t>(s)];
      slot.resize(params_.size());
      touched.assign(params_.size(), 0);
      for (std::size_t i = 0; i < tape.size(); ++i) {
        const Node<T>& node = tape.node(static_cast<int>(i));
        if (!node.leaf || !node.needs_grad) continue;
        const auto it = index_.find(node.leaf);
        if (it == index_.end())
          assertion_failed(("DataParallel: leaf '" + node.leaf->name + "' is not in the parameter list").c_str(),
                           __FILE__, __LINE__);
        const auto k = static_cast<std::size_t>(it->second);
        if (touched[k]) {
          slot[k] += node.grad;  // the parameter appears twice on the tape: tape order
        } else {
          slot[k] = node.grad;
          touched[k] = 1;
        }
      }
    }
  });
  // The reduction: sample order, then parameter order; one thread.
  for (int s = 0; s < n; ++s)
    for (std::size_t k = 0; k < params_.size(); ++k) {
      if (!touched_[static_cast<std::size_t>(s)][k]) continue;
      Parameter<T>& p = *params_[k];
      const Matrix<T>& g = slots_[static_cast<std::size_t>(s)][k];
      if (p.grad.rows() != g.rows() || p.grad.cols() != g.cols()) p.zero_grad();
      p.grad += g;
    }
  return losses;
}

template <class T>
void DataParallel<T>::evaluate(int n, const std::function<void(Tape<T>& tape, int sample)>& pass) {
  pm::parallel_for(n, 1, [&](std::ptrdiff_t begin, std::ptrdiff_t end) {
    for (std::ptrdiff_t s = begin; s < end; ++s) {
      Tape<T>& tape = acquire();
      struct Release {
        DataParallel& dp;
        Tape<T>& tape;
        ~Release() { dp.release(tape); }
      } release_on_exit{*this, tape};
      tape.clear();
      NoGradGuard<T> no_grad(tape);
      pass(tape, static_cast<int>(s));
    }
  });
}

template class DataParallel<float>;
template class DataParallel<double>;

}  // namespace pm::ad
