// First-order optimisers over any list of Parameters: the same code moves template vertices in a
// fit and network weights in training. Each step reads p.grad and updates p.value in place; the
// caller zeroes gradients (zero_grad) before the next backward pass.
#pragma once

#include <vector>

#include "autodiff/tape.h"

namespace pm::optim {

template <class T>
using ParameterList = std::vector<ad::Parameter<T>*>;

struct SgdOptions {
  double lr = 0.01;
  double momentum = 0.0;      // 0 = plain gradient descent
  bool nesterov = false;
  double weight_decay = 0.0;  // L2 term added to the gradient
};

// v <- momentum v + g;  p <- p - lr (nesterov ? g + momentum v : v)   (PyTorch's convention)
template <class T>
class Sgd {
public:
  Sgd(ParameterList<T> params, SgdOptions options);
  void step();
  void zero_grad();
  double lr() const { return options_.lr; }
  void set_lr(double lr) { options_.lr = lr; }
  const ParameterList<T>& parameters() const { return params_; }

private:
  ParameterList<T> params_;
  SgdOptions options_;
  std::vector<ad::Matrix<T>> velocity_;
};

struct AdamOptions {
  double lr = 1e-3;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double eps = 1e-8;
  double weight_decay = 0.0;  // decoupled (AdamW) when > 0
};

// Kingma & Ba 2015 with bias correction:
//   m <- b1 m + (1-b1) g;  v <- b2 v + (1-b2) g^2
//   p <- p - lr * (m / (1 - b1^t)) / (sqrt(v / (1 - b2^t)) + eps)  [- lr wd p]
template <class T>
class Adam {
public:
  Adam(ParameterList<T> params, AdamOptions options);
  void step();
  void zero_grad();
  double lr() const { return options_.lr; }
  void set_lr(double lr) { options_.lr = lr; }
  long steps_taken() const { return t_; }
  const ParameterList<T>& parameters() const { return params_; }

  // The moments and step count, for checkpoints: set_state(state()) continues bit for bit.
  // set_state throws InputError when the moments do not match the parameters' shapes.
  struct State {
    std::vector<ad::Matrix<T>> m, v;
    long t = 0;
  };
  State state() const { return State{m_, v_, t_}; }
  void set_state(State state);

private:
  ParameterList<T> params_;
  AdamOptions options_;
  std::vector<ad::Matrix<T>> m_, v_;
  long t_ = 0;
};

// Scales all gradients together so their global L2 norm is at most max_norm; returns the norm
// before clipping. max_norm <= 0 only measures.
template <class T>
double clip_grad_norm(const ParameterList<T>& params, double max_norm);

}  // namespace pm::optim
