// Reductions, products, structural and row-wise ops.
#include <doctest/doctest.h>

#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;

TEST_CASE("reductions: values against loops, gradients, empty and one-row inputs") {
  Rng rng(21);
  using Reduce = std::function<TensorD(const TensorD&)>;
  const std::vector<std::pair<const char*, Reduce>> ops = {
      {"sum", [](const TensorD& a) { return ad::sum(a); }},
      {"mean", [](const TensorD& a) { return ad::mean(a); }},
      {"row_sum", [](const TensorD& a) { return ad::row_sum(a); }},
      {"row_mean", [](const TensorD& a) { return ad::row_mean(a); }},
      {"col_sum", [](const TensorD& a) { return ad::col_sum(a); }},
      {"col_mean", [](const TensorD& a) { return ad::col_mean(a); }},
  };
  for (const auto& [name, op] : ops)
    for (auto [rows, cols] : {std::pair{5, 3}, {1, 4}, {4, 1}, {0, 3}}) {
      CAPTURE(name);
      CAPTURE(rows);
      CAPTURE(cols);
      Md x = random_matrix(rows, cols, rng);
      CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return op(in[0]); }, {x});
    }
  ad::Tape<double> t;
  Md x = random_matrix(6, 4, rng);
  auto a = t.constant(x);
  CHECK(ad::sum(a).item() == doctest::Approx(x.sum()));
  CHECK(ad::mean(a).item() == doctest::Approx(x.mean()));
  CHECK((ad::row_sum(a).value() - x.rowwise().sum()).norm() < 1e-12);
  CHECK((ad::col_mean(a).value() - x.colwise().mean()).norm() < 1e-12);
  CHECK(ad::mean(t.constant(Md(0, 3))).item() == 0.0);
}

TEST_CASE("matmul in all four transpose forms") {
  Rng rng(22);
  const Md A = random_matrix(4, 3, rng), B = random_matrix(3, 5, rng);
  const Md At = A.transpose(), Bt = B.transpose();
  const Md expected = A * B;
  const std::vector<std::tuple<Md, ad::Op, Md, ad::Op>> forms = {
      {A, ad::Op::none, B, ad::Op::none}, {At, ad::Op::transpose, B, ad::Op::none},
      {A, ad::Op::none, Bt, ad::Op::transpose}, {At, ad::Op::transpose, Bt, ad::Op::transpose}};
  for (const auto& [a, oa, b, ob] : forms) {
    ad::Tape<double> t;
    CHECK((ad::matmul(t.constant(a), t.constant(b), oa, ob).value() - expected).norm() < 1e-12);
    CHECK_GRADIENT([oa = oa, ob = ob](ad::Tape<double>&, const std::vector<TensorD>& in) {
      return ad::matmul(in[0], in[1], oa, ob);
    }, {a, b});
  }
  // Identity, one-row and empty-inner cases.
  ad::Tape<double> t;
  CHECK((ad::matmul(t.constant(A), t.constant(Md::Identity(3, 3))).value() - A).norm() == 0.0);
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::matmul(in[0], in[1]); },
                 {random_matrix(1, 3, rng), random_matrix(3, 1, rng)});
  CHECK(ad::matmul(t.constant(Md(2, 0)), t.constant(Md(0, 3))).value().isZero());
  CHECK_THROWS_WITH_AS(ad::matmul(t.constant(A), t.constant(A)), "matmul: inner dimensions differ: 4x3 times 4x3",
                       ad::ShapeError);
}

TEST_CASE("transpose, concat and slice") {
  Rng rng(23);
  const Md a = random_matrix(3, 2, rng), b = random_matrix(1, 2, rng), c = random_matrix(3, 4, rng);
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::transpose(in[0]); }, {c});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::concat_rows<double>({in[0], in[1], in[0]}); },
                 {a, b});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::concat_cols<double>({in[0], in[1]}); },
                 {a, c});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::slice_rows(in[0], 1, 2); }, {c});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::slice_cols(in[0], 1, 3); }, {c});
  ad::Tape<double> t;
  auto ta = t.constant(a), tc = t.constant(c);
  const Md cat = ad::concat_cols<double>({ta, tc}).value();
  CHECK((cat.leftCols(2) - a).norm() == 0.0);
  CHECK((cat.rightCols(4) - c).norm() == 0.0);
  CHECK((ad::slice_cols(ad::concat_cols<double>({ta, tc}), 2, 4).value() - c).norm() == 0.0);
  CHECK(ad::slice_rows(tc, 3, 0).value().rows() == 0);
  CHECK_THROWS_AS(ad::slice_rows(tc, 2, 2), ad::ShapeError);
  CHECK_THROWS_AS(ad::concat_rows<double>({ta, tc}), ad::ShapeError);
}

TEST_CASE("row-wise dot, norm, normalize and cross") {
  Rng rng(24);
  const Md a = random_matrix(5, 3, rng), b = random_matrix(5, 3, rng);
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::row_dot(in[0], in[1]); }, {a, b});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::row_norm(in[0]); }, {a});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::normalize_rows(in[0]); }, {a});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::cross_rows(in[0], in[1]); }, {a, b});
  CHECK_GRADIENT([](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::cross_rows(in[0], in[1]); },
                 {random_matrix(1, 3, rng), random_matrix(1, 3, rng)});

  ad::Tape<double> t;
  auto ta = t.constant(a), tb = t.constant(b);
  // Identities: |n| = 1, a x a = 0, <a x b, a> = 0, |a|^2 = <a, a>.
  CHECK((ad::row_norm(ad::normalize_rows(ta)).value().array() - 1.0).abs().maxCoeff() < 1e-14);
  CHECK(ad::cross_rows(ta, ta).value().norm() < 1e-15);  // not exactly 0: FMA contraction
  CHECK(ad::row_dot(ad::cross_rows(ta, tb), ta).value().cwiseAbs().maxCoeff() < 1e-14);
  CHECK((ad::square(ad::row_norm(ta)).value() - ad::row_dot(ta, ta).value()).norm() < 1e-13);
  // A zero row: norm 0 with zero gradient, normalize stays finite.
  ad::Parameter<double> z("z", Md::Zero(1, 3));
  ad::Tape<double> t2;
  auto n = ad::row_norm(t2.leaf(z));
  t2.backward(ad::sum(n));
  CHECK(z.grad.isZero());
  CHECK(ad::normalize_rows(t2.constant(Md::Zero(2, 3))).value().isZero());
}
