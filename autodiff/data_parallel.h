// Data-parallel gradients (one sample per tape, tapes in parallel), reduced in a fixed order: the
// one helper for every training loop that spreads a batch over threads.
//
//   ad::DataParallel<float> dp(model.parameters());
//   zero the gradients;  dp.accumulate(B, [&](ad::Tape<float>& tape, int s) { return loss_of(s, tape) / B; });
//   optimiser step
//
// accumulate(n, pass) runs pass(tape, s) for s = 0..n-1, concurrently on as many tapes as
// threads are free (pm::parallel_for, one sample per task). Each pass records sample s on the
// tape it is given and returns its 1 x 1 loss; the helper runs backward with the leaf gradients
// kept on the tape and copies each parameter's gradient of that sample into the sample's slot.
// When every pass is done it adds the slots into the parameters' grad in sample order
// (grad += g_0, then g_1, ...), so the result is the same bits whatever the thread count and
// whichever tape ran which sample, and equals n sequential backward passes in that order
// (tested). Leaves that are not in the parameter list trip an assertion (their gradient would
// be lost). A pass must not touch the parameters' grad; it may write its own outputs indexed by s.
// The tapes and slots are kept for the next call (no allocation in steady state).
#pragma once

#include <functional>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "autodiff/tape.h"

namespace pm::ad {

template <class T>
class DataParallel {
public:
  using Pass = std::function<Tensor<T>(Tape<T>& tape, int sample)>;

  explicit DataParallel(std::vector<Parameter<T>*> params, typename Tape<T>::Options tape_options = {});
  DataParallel(const DataParallel&) = delete;
  DataParallel& operator=(const DataParallel&) = delete;

  // Returns the losses of the samples (in sample order).
  std::vector<double> accumulate(int n, const Pass& pass);

  // Forward-only passes on the same tapes (gradient recording disabled): for validation.
  void evaluate(int n, const std::function<void(Tape<T>& tape, int sample)>& pass);

  std::size_t tapes() const { return tapes_.size(); }

private:
  Tape<T>& acquire();
  void release(Tape<T>& tape);

  std::vector<Parameter<T>*> params_;
  std::unordered_map<const Parameter<T>*, int> index_;  // lookups only, never iterated
  typename Tape<T>::Options tape_options_;
  std::vector<std::unique_ptr<Tape<T>>> tapes_;
  std::vector<Tape<T>*> free_;
  std::mutex mutex_;
  std::vector<std::vector<Matrix<T>>> slots_;  // [sample][parameter]
  std::vector<std::vector<char>> touched_;     // [sample][parameter]: the sample has a gradient for it
};

}  // namespace pm::ad
