#include "optim/optimizer.h"

#include <cmath>

#include "common/error.h"

namespace pm::optim {

namespace {

template <class T>
void check_parameters(const ParameterList<T>& params, const char* who) {
  for (const auto* p : params) {
    if (!p) throw InputError(std::string(who) + ": null parameter");
    PELVIMESH_ASSERT(p->grad.rows() == p->value.rows() && p->grad.cols() == p->value.cols());
  }
}

}  // namespace

template <class T>
Sgd<T>::Sgd(ParameterList<T> params, SgdOptions options) : params_(std::move(params)), options_(options) {
  if (!(options_.lr > 0) || options_.momentum < 0 || options_.momentum >= 1)
    throw InputError("sgd: lr must be > 0 and momentum in [0, 1)");
  check_parameters(params_, "sgd");
  for (const auto* p : params_) velocity_.push_back(ad::Matrix<T>::Zero(p->value.rows(), p->value.cols()));
}

template <class T>
void Sgd<T>::step() {
  const T lr = static_cast<T>(options_.lr), mu = static_cast<T>(options_.momentum),
          wd = static_cast<T>(options_.weight_decay);
  for (std::size_t k = 0; k < params_.size(); ++k) {
    auto& p = *params_[k];
    if (!p.requires_grad) continue;
    PELVIMESH_ASSERT(p.grad.rows() == p.value.rows() && p.grad.cols() == p.value.cols());
    auto g = (p.grad + wd * p.value).eval();
    if (mu == 0) {
      p.value -= lr * g;
      continue;
    }
    velocity_[k] = mu * velocity_[k] + g;
    if (options_.nesterov) p.value -= lr * (g + mu * velocity_[k]);
    else p.value -= lr * velocity_[k];
  }
}

template <class T>
void Sgd<T>::zero_grad() {
  for (auto* p : params_) p->zero_grad();
}

template <class T>
Adam<T>::Adam(ParameterList<T> params, AdamOptions options) : params_(std::move(params)), options_(options) {
  if (!(options_.lr > 0) || options_.beta1 < 0 || options_.beta1 >= 1 || options_.beta2 < 0 || options_.beta2 >= 1 ||
      !(options_.eps > 0))
    throw InputError("adam: lr > 0, beta1 and beta2 in [0, 1) and eps > 0 are required");
  check_parameters(params_, "adam");
  for (const auto* p : params_) {
    m_.push_back(ad::Matrix<T>::Zero(p->value.rows(), p->value.cols()));
    v_.push_back(ad::Matrix<T>::Zero(p->value.rows(), p->value.cols()));
  }
}

template <class T>
void Adam<T>::step() {
  ++t_;
  const double b1 = options_.beta1, b2 = options_.beta2;
  const T c1 = static_cast<T>(1.0 / (1.0 - std::pow(b1, static_cast<double>(t_))));
  const T c2 = static_cast<T>(1.0 / (1.0 - std::pow(b2, static_cast<double>(t_))));
  const T lr = static_cast<T>(options_.lr), eps = static_cast<T>(options_.eps);
  const T decay = static_cast<T>(1.0 - options_.lr * options_.weight_decay);
  for (std::size_t k = 0; k < params_.size(); ++k) {
    auto& p = *params_[k];
    if (!p.requires_grad) continue;
    PELVIMESH_ASSERT(p.grad.rows() == p.value.rows() && p.grad.cols() == p.value.cols());
    m_[k] = static_cast<T>(b1) * m_[k] + static_cast<T>(1 - b1) * p.grad;
    v_[k] = static_cast<T>(b2) * v_[k] + static_cast<T>(1 - b2) * p.grad.cwiseAbs2();
    if (options_.weight_decay > 0) p.value *= decay;
    p.value.array() -= lr * (m_[k].array() * c1) / ((v_[k].array() * c2).sqrt() + eps);
  }
}

template <class T>
void Adam<T>::set_state(State state) {
  if (state.m.size() != params_.size() || state.v.size() != params_.size() || state.t < 0)
    throw InputError("adam: the state holds " + std::to_string(state.m.size()) + " moments for " +
                     std::to_string(params_.size()) + " parameters");
  for (std::size_t k = 0; k < params_.size(); ++k) {
    const auto& p = params_[k]->value;
    if (state.m[k].rows() != p.rows() || state.m[k].cols() != p.cols() || state.v[k].rows() != p.rows() ||
        state.v[k].cols() != p.cols())
      throw InputError("adam: the state's moments of '" + params_[k]->name + "' do not match its shape");
  }
  m_ = std::move(state.m);
  v_ = std::move(state.v);
  t_ = state.t;
}

template <class T>
void Adam<T>::zero_grad() {
  for (auto* p : params_) p->zero_grad();
}

template <class T>
double clip_grad_norm(const ParameterList<T>& params, double max_norm) {
  double total = 0;
  for (const auto* p : params) total += p->grad.template cast<double>().squaredNorm();
  const double norm = std::sqrt(total);
  if (max_norm > 0 && norm > max_norm) {
    const T scale = static_cast<T>(max_norm / norm);
    for (auto* p : params) p->grad *= scale;
  }
  return norm;
}

template class Sgd<float>;
template class Sgd<double>;
template class Adam<float>;
template class Adam<double>;
template double clip_grad_norm<float>(const ParameterList<float>&, double);
template double clip_grad_norm<double>(const ParameterList<double>&, double);

}  // namespace pm::optim
