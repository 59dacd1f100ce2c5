#include "autodiff/ops_rows.h"

#include <cmath>

#include "autodiff/kernels.h"

namespace pm::ad {

namespace {

template <class T>
void check_same_shape(const char* op, const Tensor<T>& a, const Tensor<T>& b) {
  a.tape().check_same(b, op);
  if (a.rows() != b.rows() || a.cols() != b.cols())
    throw_shape_error(op, "shapes differ: " + a.shape() + " and " + b.shape());
}

}  // namespace

// d <a, b> = <b, da> + <a, db>
template <class T> Tensor<T> row_dot(const Tensor<T>& a, const Tensor<T>& b) {
  check_same_shape("row_dot", a, b);
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("row_dot", {a, b}, a.rows(), 1);
  const Matrix<T>& x = t.value(a);
  const Matrix<T>& y = t.value(b);
  detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index r = r0; r < r1; ++r) n.value(r, 0) = x.row(r).dot(y.row(r));
  });
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& x = t.value(n.in[0]);
    const Matrix<T>& y = t.value(n.in[1]);
    Matrix<T>* gx = t.grad_if(n.in[0]);
    Matrix<T>* gy = t.grad_if(n.in[1]);
    detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index r = r0; r < r1; ++r) {
        if (gx) gx->row(r) += n.grad(r, 0) * y.row(r);
        if (gy) gy->row(r) += n.grad(r, 0) * x.row(r);
      }
    });
  });
}

// d|a| = <a/|a|, da>  (0 when a = 0)
template <class T> Tensor<T> row_norm(const Tensor<T>& a) {
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("row_norm", {a}, a.rows(), 1);
  const Matrix<T>& x = t.value(a);
  detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index r = r0; r < r1; ++r) n.value(r, 0) = x.row(r).norm();
  });
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& x = t.value(n.in[0]);
    Matrix<T>& g = t.grad(n.in[0]);
    detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index r = r0; r < r1; ++r)
        if (n.value(r, 0) > 0) g.row(r) += (n.grad(r, 0) / n.value(r, 0)) * x.row(r);
    });
  });
}

// y = a / s with s = max(|a|, eps):  dy = (da - y <y, da>) / s when |a| > eps, else da / eps
template <class T> Tensor<T> normalize_rows(const Tensor<T>& a, T eps) {
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("normalize_rows", {a}, a.rows(), a.cols());
  const Matrix<T>& x = t.value(a);
  n.saved.resize(x.rows(), 1);  // the divisor s per row
  detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index r = r0; r < r1; ++r) {
      const T s = std::max(x.row(r).norm(), eps);
      n.saved(r, 0) = s;
      n.value.row(r) = x.row(r) / s;
    }
  });
  n.p[0] = static_cast<double>(eps);
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    Matrix<T>& g = t.grad(n.in[0]);
    const T eps = static_cast<T>(n.p[0]);
    const Matrix<T>& x = t.value(n.in[0]);
    detail::for_row_blocks(x.rows(), x.cols(), [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index r = r0; r < r1; ++r) {
        const T s = n.saved(r, 0);
        if (s > eps) g.row(r) += (n.grad.row(r) - n.value.row(r) * n.value.row(r).dot(n.grad.row(r))) / s;
        else g.row(r) += n.grad.row(r) / s;
      }
    });
  });
}

// d(a x b) = da x b + a x db;  so ga += b x g and gb += g x a
template <class T> Tensor<T> cross_rows(const Tensor<T>& a, const Tensor<T>& b) {
  check_same_shape("cross_rows", a, b);
  if (a.cols() != 3) throw_shape_error("cross_rows", "expected R x 3 operands, got " + a.shape());
  Tape<T>& t = a.tape();
  Node<T>& n = t.push("cross_rows", {a, b}, a.rows(), 3);
  const Matrix<T>& x = t.value(a);
  const Matrix<T>& y = t.value(b);
  auto cross = [](const T* u, const T* v, T* w) {
    w[0] = u[1] * v[2] - u[2] * v[1];
    w[1] = u[2] * v[0] - u[0] * v[2];
    w[2] = u[0] * v[1] - u[1] * v[0];
  };
  detail::for_row_blocks(x.rows(), 3, [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    for (Index r = r0; r < r1; ++r) cross(&x(r, 0), &y(r, 0), &n.value(r, 0));
  });
  return t.record(n, [](Tape<T>& t, const Node<T>& n) {
    const Matrix<T>& x = t.value(n.in[0]);
    const Matrix<T>& y = t.value(n.in[1]);
    Matrix<T>* gx = t.grad_if(n.in[0]);
    Matrix<T>* gy = t.grad_if(n.in[1]);
    detail::for_row_blocks(x.rows(), 3, [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
      for (Index r = r0; r < r1; ++r) {
        const T* g = &n.grad(r, 0);
        const T* u = &x(r, 0);
        const T* v = &y(r, 0);
        if (gx) {
          T* o = &(*gx)(r, 0);
          o[0] += v[1] * g[2] - v[2] * g[1];
          o[1] += v[2] * g[0] - v[0] * g[2];
          o[2] += v[0] * g[1] - v[1] * g[0];
        }
        if (gy) {
          T* o = &(*gy)(r, 0);
          o[0] += g[1] * u[2] - g[2] * u[1];
          o[1] += g[2] * u[0] - g[0] * u[2];
          o[2] += g[0] * u[1] - g[1] * u[0];
        }
      }
    });
  });
}

#define PM_INSTANTIATE(T)                                              \
  template Tensor<T> row_dot(const Tensor<T>&, const Tensor<T>&);      \
  template Tensor<T> row_norm(const Tensor<T>&);                       \
  template Tensor<T> normalize_rows(const Tensor<T>&, T);              \
  template Tensor<T> cross_rows(const Tensor<T>&, const Tensor<T>&);
PM_INSTANTIATE(float)
PM_INSTANTIATE(double)

}  // namespace pm::ad
