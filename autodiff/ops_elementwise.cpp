#include "autodiff/ops_elementwise.h"

#include <cmath>

#include "autodiff/kernels.h"

namespace pm::ad {

namespace {

using detail::Broadcast;

// Forward and backward of a broadcasting binary op from two stateless functors:
//   Fwd()(a, b) -> out;  Da()(a, b, out, g) and Db()(a, b, out, g) -> local gradient terms.
template <class T, class Fwd, class Da, class Db>
Tensor<T> binary(const char* op, const Tensor<T>& a, const Tensor<T>& b) {
  Tape<T>& t = a.tape();
  t.check_same(b, op);
  const Broadcast s = detail::broadcast_shapes(op, a.rows(), a.cols(), b.rows(), b.cols());
  Node<T>& n = t.push(op, {a, b}, s.rows, s.cols);
  detail::broadcast_apply(s, t.value(a), t.value(b), n.value, Fwd{});
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& va = t.value(n.in[0]);
    const Matrix<T>& vb = t.value(n.in[1]);
    const Broadcast s = detail::broadcast_shapes(n.op, va.rows(), va.cols(), vb.rows(), vb.cols());
    if (Matrix<T>* ga = t.grad_if(n.in[0])) detail::accumulate_broadcast(s, *ga, true, va, vb, n.value, n.grad, Da{});
    if (Matrix<T>* gb = t.grad_if(n.in[1])) detail::accumulate_broadcast(s, *gb, false, va, vb, n.value, n.grad, Db{});
  });
}

// A unary op y = Fwd()(x, p) with dy/dx = Deriv()(x, y, p); p = the node's scalar parameters.
template <class T, class Fwd, class Deriv>
Tensor<T> unary(const char* op, const Tensor<T>& a, double p0 = 0, double p1 = 0) {
  Tape<T>& t = a.tape();
  Node<T>& n = t.push(op, {a}, a.rows(), a.cols());
  n.p = {p0, p1, 0};
  const T* x = t.value(a).data();
  T* y = n.value.data();
  const T q0 = static_cast<T>(p0), q1 = static_cast<T>(p1);
  detail::for_each_element(n.value.size(), [&](Index i) { y[i] = Fwd{}(x[i], q0, q1); });
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const T* x = t.value(n.in[0]).data();
    const T* y = n.value.data();
    const T* g = n.grad.data();
    T* gx = t.grad(n.in[0]).data();
    const T q0 = static_cast<T>(n.p[0]), q1 = static_cast<T>(n.p[1]);
    detail::for_each_element(n.value.size(), [&](Index i) { gx[i] += g[i] * Deriv{}(x[i], y[i], q0, q1); });
  });
}

}  // namespace

// d(a+b) = da + db
template <class T> Tensor<T> add(const Tensor<T>& a, const Tensor<T>& b) {
  return binary<T, decltype([](T x, T y) { return x + y; }), decltype([](T, T, T, T g) { return g; }),
                decltype([](T, T, T, T g) { return g; })>("add", a, b);
}

// d(a-b) = da - db
template <class T> Tensor<T> sub(const Tensor<T>& a, const Tensor<T>& b) {
  return binary<T, decltype([](T x, T y) { return x - y; }), decltype([](T, T, T, T g) { return g; }),
                decltype([](T, T, T, T g) { return -g; })>("sub", a, b);
}

// d(ab) = b da + a db
template <class T> Tensor<T> mul(const Tensor<T>& a, const Tensor<T>& b) {
  return binary<T, decltype([](T x, T y) { return x * y; }), decltype([](T, T y, T, T g) { return g * y; }),
                decltype([](T x, T, T, T g) { return g * x; })>("mul", a, b);
}

// d(a/b) = da / b - (a/b) db / b
template <class T> Tensor<T> div(const Tensor<T>& a, const Tensor<T>& b) {
  return binary<T, decltype([](T x, T y) { return x / y; }), decltype([](T, T y, T, T g) { return g / y; }),
                decltype([](T, T y, T o, T g) { return -g * o / y; })>("div", a, b);
}

// d(a+s) = da
template <class T> Tensor<T> add(const Tensor<T>& a, T s) {
  return unary<T, decltype([](T x, T p, T) { return x + p; }), decltype([](T, T, T, T) { return T(1); })>(
      "add_scalar", a, s);
}

// d(sa) = s da
template <class T> Tensor<T> mul(const Tensor<T>& a, T s) {
  return unary<T, decltype([](T x, T p, T) { return x * p; }), decltype([](T, T, T p, T) { return p; })>(
      "mul_scalar", a, s);
}

// d(s-a) = -da
template <class T> Tensor<T> rsub(T s, const Tensor<T>& a) {
  return unary<T, decltype([](T x, T p, T) { return p - x; }), decltype([](T, T, T, T) { return T(-1); })>(
      "rsub_scalar", a, s);
}

// d(s/a) = -(s/a) da / a
template <class T> Tensor<T> rdiv(T s, const Tensor<T>& a) {
  return unary<T, decltype([](T x, T p, T) { return p / x; }), decltype([](T x, T y, T, T) { return -y / x; })>(
      "rdiv_scalar", a, s);
}

// d(-a) = -da
template <class T> Tensor<T> neg(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return -x; }), decltype([](T, T, T, T) { return T(-1); })>("neg", a);
}

// d exp(a) = exp(a) da
template <class T> Tensor<T> exp(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return std::exp(x); }), decltype([](T, T y, T, T) { return y; })>(
      "exp", a);
}

// d log(a) = da / a
template <class T> Tensor<T> log(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return std::log(x); }), decltype([](T x, T, T, T) { return T(1) / x; })>(
      "log", a);
}

// d sqrt(a) = da / (2 sqrt(a))
template <class T> Tensor<T> sqrt(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return std::sqrt(x); }),
               decltype([](T, T y, T, T) { return T(0.5) / y; })>("sqrt", a);
}

// d a^2 = 2a da
template <class T> Tensor<T> square(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return x * x; }), decltype([](T x, T, T, T) { return T(2) * x; })>(
      "square", a);
}

// d a^p = p a^(p-1) da
template <class T> Tensor<T> pow(const Tensor<T>& a, T exponent) {
  return unary<T, decltype([](T x, T p, T) { return std::pow(x, p); }),
               decltype([](T x, T, T p, T) { return p * std::pow(x, p - T(1)); })>("pow", a, exponent);
}

// d|a| = sign(a) da (0 at the kink)
template <class T> Tensor<T> abs(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return std::abs(x); }),
               decltype([](T x, T, T, T) { return T((x > 0) - (x < 0)); })>("abs", a);
}

// d clamp(a, lo, hi) = da where lo < a < hi, else 0
template <class T> Tensor<T> clamp(const Tensor<T>& a, T lo, T hi) {
  if (!(lo <= hi)) throw_shape_error("clamp", "lower bound above upper bound");
  return unary<T, decltype([](T x, T l, T h) { return x < l ? l : (x > h ? h : x); }),
               decltype([](T x, T, T l, T h) { return T(x > l && x < h); })>("clamp", a, lo, hi);
}

// d relu(a) = [a > 0] da
template <class T> Tensor<T> relu(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return x > 0 ? x : T(0); }),
               decltype([](T x, T, T, T) { return T(x > 0); })>("relu", a);
}

// d leaky_relu(a) = (a > 0 ? 1 : slope) da
template <class T> Tensor<T> leaky_relu(const Tensor<T>& a, T slope) {
  return unary<T, decltype([](T x, T s, T) { return x > 0 ? x : s * x; }),
               decltype([](T x, T, T s, T) { return x > 0 ? T(1) : s; })>("leaky_relu", a, slope);
}

// gelu(a) = a Phi(a);  d gelu(a) = (Phi(a) + a phi(a)) da, Phi/phi the standard normal cdf/pdf
template <class T> Tensor<T> gelu(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return T(0.5) * x * (T(1) + std::erf(x * T(0.70710678118654752))); }),
               decltype([](T x, T, T, T) {
                 return T(0.5) * (T(1) + std::erf(x * T(0.70710678118654752))) +
                        x * T(0.39894228040143268) * std::exp(T(-0.5) * x * x);
               })>("gelu", a);
}

// silu(a) = a sigmoid(a);  d silu(a) = (s + a s (1 - s)) da with s = sigmoid(a)
template <class T> Tensor<T> silu(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return x / (T(1) + std::exp(-x)); }),
               decltype([](T x, T, T, T) {
                 const T s = T(1) / (T(1) + std::exp(-x));
                 return s + x * s * (T(1) - s);
               })>("silu", a);
}

// d tanh(a) = (1 - tanh(a)^2) da
template <class T> Tensor<T> tanh(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) { return std::tanh(x); }),
               decltype([](T, T y, T, T) { return T(1) - y * y; })>("tanh", a);
}

// d sigmoid(a) = s (1 - s) da; the forward is split by sign so exp never overflows
template <class T> Tensor<T> sigmoid(const Tensor<T>& a) {
  return unary<T, decltype([](T x, T, T) {
                 if (x >= 0) return T(1) / (T(1) + std::exp(-x));
                 const T e = std::exp(x);
                 return e / (T(1) + e);
               }),
               decltype([](T, T y, T, T) { return y * (T(1) - y); })>("sigmoid", a);
}

#define PM_INSTANTIATE(T)                                                  \
  template Tensor<T> add(const Tensor<T>&, const Tensor<T>&);              \
  template Tensor<T> sub(const Tensor<T>&, const Tensor<T>&);              \
  template Tensor<T> mul(const Tensor<T>&, const Tensor<T>&);              \
  template Tensor<T> div(const Tensor<T>&, const Tensor<T>&);              \
  template Tensor<T> add(const Tensor<T>&, T);                             \
  template Tensor<T> mul(const Tensor<T>&, T);                             \
  template Tensor<T> rsub(T, const Tensor<T>&);                            \
  template Tensor<T> rdiv(T, const Tensor<T>&);                            \
  template Tensor<T> neg(const Tensor<T>&);                                \
  template Tensor<T> exp(const Tensor<T>&);                                \
  template Tensor<T> log(const Tensor<T>&);                                \
  template Tensor<T> sqrt(const Tensor<T>&);                               \
  template Tensor<T> square(const Tensor<T>&);                             \
  template Tensor<T> pow(const Tensor<T>&, T);                             \
  template Tensor<T> abs(const Tensor<T>&);                                \
  template Tensor<T> clamp(const Tensor<T>&, T, T);                        \
  template Tensor<T> relu(const Tensor<T>&);                               \
  template Tensor<T> leaky_relu(const Tensor<T>&, T);                      \
  template Tensor<T> gelu(const Tensor<T>&);                               \
  template Tensor<T> silu(const Tensor<T>&);                               \
  template Tensor<T> tanh(const Tensor<T>&);                               \
  template Tensor<T> sigmoid(const Tensor<T>&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::ad
