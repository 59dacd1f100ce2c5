// How a layer puts its parameters on a tape: bind(t, p) is t.leaf(p), unless a
// ParameterOverride is alive on this thread and names p, in which case the tensor given for p
// is used instead. The override exists for gradient checks of whole layers: the harness owns
// its inputs as leaves, so a check routes each layer parameter to one of those inputs and
// differentiates the layer with respect to its weights exactly as training does. It is a scoped
// guard (like ad::NoGradGuard); nesting restores the previous override on destruction.
#pragma once

#include <utility>
#include <vector>

#include "autodiff/tape.h"

namespace pm::nn {

template <class T>
class ParameterOverride {
public:
  using Entries = std::vector<std::pair<const ad::Parameter<T>*, ad::Tensor<T>>>;

  explicit ParameterOverride(Entries entries) : entries_(std::move(entries)), previous_(active()) { active() = this; }
  ~ParameterOverride() { active() = previous_; }
  ParameterOverride(const ParameterOverride&) = delete;
  ParameterOverride& operator=(const ParameterOverride&) = delete;

  static const ad::Tensor<T>* find(const ad::Parameter<T>* p) {
    for (const ParameterOverride* o = active(); o; o = o->previous_)
      for (const auto& [q, tensor] : o->entries_)
        if (q == p) return &tensor;
    return nullptr;
  }

private:
  static ParameterOverride*& active() {
    thread_local ParameterOverride* current = nullptr;
    return current;
  }
  Entries entries_;
  ParameterOverride* previous_;
};

template <class T>
ad::Tensor<T> bind(ad::Tape<T>& t, ad::Parameter<T>& p) {
  if (const ad::Tensor<T>* o = ParameterOverride<T>::find(&p)) return *o;
  return t.leaf(p);
}

}  // namespace pm::nn
