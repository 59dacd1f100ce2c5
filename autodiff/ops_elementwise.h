// Element-wise ops. Binary ops broadcast a 1 x 1, 1 x C (row) or R x 1 (column) operand against
// the other; the gradient of a broadcast operand is summed over the broadcast axes.
#pragma once

#include "autodiff/tape.h"

namespace pm::ad {

template <class T> Tensor<T> add(const Tensor<T>& a, const Tensor<T>& b);
template <class T> Tensor<T> sub(const Tensor<T>& a, const Tensor<T>& b);
template <class T> Tensor<T> mul(const Tensor<T>& a, const Tensor<T>& b);
template <class T> Tensor<T> div(const Tensor<T>& a, const Tensor<T>& b);

// With a plain scalar (no node for the scalar).
template <class T> Tensor<T> add(const Tensor<T>& a, T s);
template <class T> Tensor<T> mul(const Tensor<T>& a, T s);
template <class T> Tensor<T> rsub(T s, const Tensor<T>& a);  // s - a
template <class T> Tensor<T> rdiv(T s, const Tensor<T>& a);  // s / a

template <class T> Tensor<T> neg(const Tensor<T>& a);
template <class T> Tensor<T> exp(const Tensor<T>& a);
template <class T> Tensor<T> log(const Tensor<T>& a);    // a > 0
template <class T> Tensor<T> sqrt(const Tensor<T>& a);   // a > 0 for a finite gradient
template <class T> Tensor<T> square(const Tensor<T>& a);
template <class T> Tensor<T> pow(const Tensor<T>& a, T exponent);  // a > 0 unless the exponent is an integer
template <class T> Tensor<T> abs(const Tensor<T>& a);    // gradient sign(a), 0 at 0
template <class T> Tensor<T> clamp(const Tensor<T>& a, T lo, T hi);  // gradient 1 strictly inside, else 0
template <class T> Tensor<T> relu(const Tensor<T>& a);
template <class T> Tensor<T> leaky_relu(const Tensor<T>& a, T slope = T(0.01));
template <class T> Tensor<T> gelu(const Tensor<T>& a);   // exact (erf) form
template <class T> Tensor<T> silu(const Tensor<T>& a);
template <class T> Tensor<T> tanh(const Tensor<T>& a);
template <class T> Tensor<T> sigmoid(const Tensor<T>& a);

template <class T> Tensor<T> operator+(const Tensor<T>& a, const Tensor<T>& b) { return add(a, b); }
template <class T> Tensor<T> operator-(const Tensor<T>& a, const Tensor<T>& b) { return sub(a, b); }
template <class T> Tensor<T> operator*(const Tensor<T>& a, const Tensor<T>& b) { return mul(a, b); }
template <class T> Tensor<T> operator/(const Tensor<T>& a, const Tensor<T>& b) { return div(a, b); }
template <class T> Tensor<T> operator-(const Tensor<T>& a) { return neg(a); }
template <class T> Tensor<T> operator+(const Tensor<T>& a, T s) { return add(a, s); }
template <class T> Tensor<T> operator+(T s, const Tensor<T>& a) { return add(a, s); }
template <class T> Tensor<T> operator-(const Tensor<T>& a, T s) { return add(a, -s); }
template <class T> Tensor<T> operator-(T s, const Tensor<T>& a) { return rsub(s, a); }
template <class T> Tensor<T> operator*(const Tensor<T>& a, T s) { return mul(a, s); }
template <class T> Tensor<T> operator*(T s, const Tensor<T>& a) { return mul(a, s); }
template <class T> Tensor<T> operator/(const Tensor<T>& a, T s) { return mul(a, T(1) / s); }
template <class T> Tensor<T> operator/(T s, const Tensor<T>& a) { return rdiv(s, a); }

}  // namespace pm::ad
