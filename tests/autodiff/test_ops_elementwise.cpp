#include <doctest/doctest.h>

#include <cmath>

#include "tests/support/gradcheck.h"

using namespace pm;
using namespace pm::test;
namespace ad = pm::ad;

namespace {

struct UnaryCase {
  const char* name;
  std::function<TensorD(const TensorD&)> op;
  double lo, hi;               // input domain
  std::vector<double> kinks;
  std::function<double(double)> reference;  // plain scalar formula
};

std::vector<UnaryCase> unary_cases() {
  return {
      {"neg", [](const TensorD& a) { return ad::neg(a); }, -2, 2, {}, [](double x) { return -x; }},
      {"exp", [](const TensorD& a) { return ad::exp(a); }, -2, 2, {}, [](double x) { return std::exp(x); }},
      {"log", [](const TensorD& a) { return ad::log(a); }, 0.2, 3, {}, [](double x) { return std::log(x); }},
      {"sqrt", [](const TensorD& a) { return ad::sqrt(a); }, 0.2, 3, {}, [](double x) { return std::sqrt(x); }},
      {"square", [](const TensorD& a) { return ad::square(a); }, -2, 2, {}, [](double x) { return x * x; }},
      {"pow", [](const TensorD& a) { return ad::pow(a, 2.5); }, 0.2, 3, {}, [](double x) { return std::pow(x, 2.5); }},
      {"abs", [](const TensorD& a) { return ad::abs(a); }, -2, 2, {0.0}, [](double x) { return std::abs(x); }},
      {"clamp", [](const TensorD& a) { return ad::clamp(a, -0.5, 0.7); }, -2, 2, {-0.5, 0.7},
       [](double x) { return std::min(0.7, std::max(-0.5, x)); }},
      {"relu", [](const TensorD& a) { return ad::relu(a); }, -2, 2, {0.0}, [](double x) { return x > 0 ? x : 0; }},
      {"leaky_relu", [](const TensorD& a) { return ad::leaky_relu(a, 0.1); }, -2, 2, {0.0},
       [](double x) { return x > 0 ? x : 0.1 * x; }},
      {"gelu", [](const TensorD& a) { return ad::gelu(a); }, -3, 3, {},
       [](double x) { return 0.5 * x * (1 + std::erf(x / std::sqrt(2.0))); }},
      {"silu", [](const TensorD& a) { return ad::silu(a); }, -3, 3, {}, [](double x) { return x / (1 + std::exp(-x)); }},
      {"tanh", [](const TensorD& a) { return ad::tanh(a); }, -3, 3, {}, [](double x) { return std::tanh(x); }},
      {"sigmoid", [](const TensorD& a) { return ad::sigmoid(a); }, -4, 4, {},
       [](double x) { return 1 / (1 + std::exp(-x)); }},
      {"add_scalar", [](const TensorD& a) { return a + 1.5; }, -2, 2, {}, [](double x) { return x + 1.5; }},
      {"mul_scalar", [](const TensorD& a) { return a * -2.5; }, -2, 2, {}, [](double x) { return -2.5 * x; }},
      {"rsub_scalar", [](const TensorD& a) { return 3.0 - a; }, -2, 2, {}, [](double x) { return 3 - x; }},
      {"rdiv_scalar", [](const TensorD& a) { return 2.0 / a; }, 0.5, 3, {}, [](double x) { return 2 / x; }},
  };
}

}  // namespace

TEST_CASE("unary ops: values match the scalar formula and gradients match finite differences") {
  Rng rng(11);
  for (const auto& c : unary_cases()) {
    for (auto [rows, cols] : {std::pair{4, 3}, {1, 5}, {1, 1}, {0, 3}}) {
      CAPTURE(c.name);
      CAPTURE(rows);
      Md x = away_from_kinks(random_matrix(rows, cols, rng, c.lo, c.hi), c.kinks, 1e-2);
      ad::Tape<double> tape;
      const Md y = c.op(tape.constant(x)).value();
      REQUIRE(y.rows() == rows);
      REQUIRE(y.cols() == cols);
      for (ad::Index i = 0; i < x.size(); ++i) CHECK(y.data()[i] == doctest::Approx(c.reference(x.data()[i])).epsilon(1e-12));
      CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return c.op(in[0]); }, {x});
    }
  }
}

TEST_CASE("binary ops broadcast scalars, rows and columns in either operand") {
  Rng rng(12);
  const std::vector<std::pair<int, int>> shapes = {{3, 4}, {1, 4}, {3, 1}, {1, 1}};
  using BinaryOp = std::function<TensorD(const TensorD&, const TensorD&)>;
  const std::vector<std::pair<const char*, BinaryOp>> ops = {
      {"add", [](const TensorD& a, const TensorD& b) { return a + b; }},
      {"sub", [](const TensorD& a, const TensorD& b) { return a - b; }},
      {"mul", [](const TensorD& a, const TensorD& b) { return a * b; }},
      {"div", [](const TensorD& a, const TensorD& b) { return a / b; }},
  };
  for (const auto& [name, op] : ops)
    for (auto sa : shapes)
      for (auto sb : shapes) {
        CAPTURE(name);
        CAPTURE(sa.first * 10 + sa.second);
        CAPTURE(sb.first * 10 + sb.second);
        Md a = random_matrix(sa.first, sa.second, rng, 0.5, 2.0);
        Md b = random_matrix(sb.first, sb.second, rng, 0.5, 2.0);
        CHECK_GRADIENT([&](ad::Tape<double>&, const std::vector<TensorD>& in) { return op(in[0], in[1]); }, {a, b});
        // Value against an explicit loop over the broadcast shape.
        ad::Tape<double> tape;
        const Md y = op(tape.constant(a), tape.constant(b)).value();
        const int rows = std::max(sa.first, sb.first), cols = std::max(sa.second, sb.second);
        REQUIRE(y.rows() == rows);
        REQUIRE(y.cols() == cols);
        for (int i = 0; i < rows; ++i)
          for (int j = 0; j < cols; ++j) {
            const double x1 = a(sa.first == 1 ? 0 : i, sa.second == 1 ? 0 : j);
            const double x2 = b(sb.first == 1 ? 0 : i, sb.second == 1 ? 0 : j);
            const double expected = name[0] == 'a' ? x1 + x2 : name[0] == 's' ? x1 - x2 : name[0] == 'm' ? x1 * x2 : x1 / x2;
            CHECK(y(i, j) == doctest::Approx(expected).epsilon(1e-14));
          }
      }
}

TEST_CASE("binary ops reject incompatible shapes naming the op and both shapes") {
  ad::Tape<float> tape;
  auto a = tape.constant(3, 4, 1.0f);
  auto b = tape.constant(2, 4, 1.0f);
  CHECK_THROWS_WITH_AS(ad::add(a, b), "add: cannot broadcast 3x4 with 2x4", ad::ShapeError);
  ad::Tape<float> other;
  auto c = other.constant(3, 4, 1.0f);
  CHECK_THROWS_AS(ad::mul(a, c), ad::ShapeError);
}

TEST_CASE("extreme values: sigmoid saturates without NaN, check-finite mode names the first bad op") {
  ad::Tape<float> tape;
  Md x(1, 4);
  x << -1000, -80, 80, 1000;
  auto s = ad::sigmoid(tape.constant(ad::Matrix<float>(x.cast<float>())));
  CHECK(s.value().allFinite());
  CHECK(s.value()(0, 0) == 0.0f);
  CHECK(s.value()(0, 3) == 1.0f);
  auto th = ad::tanh(tape.constant(ad::Matrix<float>(x.cast<float>())));
  CHECK(th.value()(0, 0) == -1.0f);

  ad::Tape<float> checked(ad::Tape<float>::Options{true});
  auto big = checked.constant(1, 2, 100.0f);
  CHECK_NOTHROW(ad::mul(big, 2.0f));
  CHECK_THROWS_WITH_AS(ad::exp(big), doctest::Contains("op 'exp'"), ad::NonFiniteError);  // exp(100) > FLT_MAX
  auto zero = checked.constant(1, 1, 0.0f);
  CHECK_THROWS_WITH_AS(ad::log(zero), doctest::Contains("op 'log'"), ad::NonFiniteError);
  ad::Tape<float> unchecked;
  CHECK(std::isinf(ad::exp(unchecked.constant(1, 1, 100.0f)).item()));
}
