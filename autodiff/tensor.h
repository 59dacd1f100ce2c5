// Basic types of the autodiff engine: dense row-major matrices and its typed errors.
//
// Every tensor is 2-D (rows x cols, row-major). Batches and graphs are expressed with index
// arrays (segment ids, edge lists) rather than N-D shapes. The engine computes in float; every op
// is also instantiated for double so the gradient-check harness can use central differences.
#pragma once

#include <span>
#include <stdexcept>
#include <string>

#include <Eigen/Core>

namespace pm::ad {

template <class T>
using Matrix = Eigen::Matrix<T, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
using Index = Eigen::Index;
using IndexSpan = std::span<const int>;

inline IndexSpan as_span(const Eigen::VectorXi& v) { return {v.data(), static_cast<std::size_t>(v.size())}; }

// An op was given operands of incompatible shapes (a programming error in the caller).
class ShapeError : public std::logic_error {
public:
  using std::logic_error::logic_error;
};

// Raised in check-finite mode by the first op whose output holds a NaN or an infinity.
class NonFiniteError : public std::runtime_error {
public:
  using std::runtime_error::runtime_error;
};

inline std::string shape_string(Index rows, Index cols) {
  return std::to_string(rows) + "x" + std::to_string(cols);
}

[[noreturn]] void throw_shape_error(const char* op, const std::string& what);

}  // namespace pm::ad
