#include <doctest/doctest.h>

#include <limits>

#include "common/parallel.h"
#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;

TEST_CASE("gather and scatter-add rows: gradients, repeated indices, empty, range checks") {
  Rng rng(31);
  const Md a = random_matrix(5, 3, rng);
  const std::vector<int> idx = {4, 0, 0, 2, 4, 4};
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::gather_rows(in[0], idx); }, {a});
  const Md b = random_matrix(6, 3, rng);
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::scatter_add_rows(in[0], idx, 7); },
                 {b});
  ad::Tape<double> t;
  CHECK(ad::gather_rows(t.constant(a), std::vector<int>{}).value().rows() == 0);
  CHECK(ad::scatter_add_rows(t.constant(Md(0, 3)), std::vector<int>{}, 4).value().isZero());
  // scatter(gather) with a permutation is the identity.
  const std::vector<int> perm = {3, 1, 4, 0, 2};
  CHECK((ad::scatter_add_rows(ad::gather_rows(t.constant(a), perm), perm, 5).value() - a).norm() == 0.0);
  CHECK_THROWS_WITH_AS(ad::gather_rows(t.constant(a), std::vector<int>{0, 5}),
                       "gather_rows: index 5 at position 1 outside [0, 5)", ad::ShapeError);
  CHECK_THROWS_AS(ad::scatter_add_rows(t.constant(a), std::vector<int>{0, 1}, 3), ad::ShapeError);
}

TEST_CASE("segment sum, mean, max and softmax against naive loops") {
  Rng rng(32);
  const Md a = random_matrix(7, 2, rng);
  const std::vector<int> seg = {2, 0, 2, 2, 0, 3, 3};  // segment 1 is empty, rows not contiguous
  const int S = 4;
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::segment_sum(in[0], seg, S); }, {a});
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::segment_mean(in[0], seg, S); }, {a});
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::segment_max(in[0], seg, S); }, {a});
  CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return ad::segment_softmax(in[0], seg, S); },
                 {a});

  ad::Tape<double> t;
  auto ta = t.constant(a);
  const Md sum = ad::segment_sum(ta, seg, S).value();
  const Md mean = ad::segment_mean(ta, seg, S).value();
  const Md mx = ad::segment_max(ta, seg, S).value();
  const Md sm = ad::segment_softmax(ta, seg, S).value();
  for (int s = 0; s < S; ++s)
    for (int c = 0; c < 2; ++c) {
      double total = 0, best = -std::numeric_limits<double>::infinity(), z = 0;
      int count = 0;
      for (int r = 0; r < 7; ++r)
        if (seg[r] == s) total += a(r, c), ++count, best = std::max(best, a(r, c));
      for (int r = 0; r < 7; ++r)
        if (seg[r] == s) z += std::exp(a(r, c) - best);
      CHECK(sum(s, c) == doctest::Approx(total));
      CHECK(mean(s, c) == doctest::Approx(count ? total / count : 0.0));
      CHECK(mx(s, c) == (count ? best : 0.0));
      double softmax_total = 0;
      for (int r = 0; r < 7; ++r)
        if (seg[r] == s) {
          CHECK(sm(r, c) == doctest::Approx(std::exp(a(r, c) - best) / z));
          softmax_total += sm(r, c);
        }
      if (count) CHECK(softmax_total == doctest::Approx(1.0));
    }
  // Extreme logits stay finite (max subtraction).
  Md big(3, 1);
  big << 1000, 999, -1000;
  const Md s2 = ad::segment_softmax(t.constant(big), std::vector<int>{0, 0, 0}, 1).value();
  CHECK(s2.allFinite());
  CHECK(s2.sum() == doctest::Approx(1.0));
}

TEST_CASE("large scatters are deterministic and equal to the serial loop for 1 and 2 threads") {
  Rng rng(33);
  const int n = 200000, targets = 5000;
  ad::Matrix<float> src(n, 3);
  for (int i = 0; i < src.size(); ++i) src.data()[i] = static_cast<float>(rng.uniform(-1, 1));
  std::vector<int> idx(n);
  for (int& i : idx) i = static_cast<int>(rng.below(targets));
  ad::Matrix<float> serial = ad::Matrix<float>::Zero(targets, 3);
  for (int i = 0; i < n; ++i) serial.row(idx[i]) += src.row(i);
  for (int threads : {1, 2}) {
    ThreadLimit limit(threads);
    ad::Tape<float> t;
    const ad::Matrix<float> out = ad::scatter_add_rows(t.constant(src), idx, targets).value();
    CHECK(out == serial);  // same order of additions, so the same bits
  }
}
