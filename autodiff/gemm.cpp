#include "autodiff/gemm.h"

#include "common/parallel.h"

namespace pm::ad {

template <class T>
void gemm_accumulate(Matrix<T>& C, const Matrix<T>& A, Op op_a, const Matrix<T>& B, Op op_b) {
  const Index m = C.rows(), n = C.cols();
  const Index k = op_a == Op::none ? A.cols() : A.rows();
  if (m == 0 || n == 0 || k == 0) return;
  auto block = [&](std::ptrdiff_t r0, std::ptrdiff_t r1) {
    auto c = C.middleRows(r0, r1 - r0);
    if (op_a == Op::none) {
      auto a = A.middleRows(r0, r1 - r0);
      if (op_b == Op::none) c.noalias() += a * B;
      else c.noalias() += a * B.transpose();
    } else {
      auto a = A.middleCols(r0, r1 - r0).transpose();
      if (op_b == Op::none) c.noalias() += a * B;
      else c.noalias() += a * B.transpose();
    }
  };
  // Small products run serially; otherwise ~64 KFLOP-row blocks of at least 16 rows.
  const double flops = 2.0 * static_cast<double>(m) * static_cast<double>(n) * static_cast<double>(k);
  if (flops < 4.0e6 || m < 32) {
    block(0, m);
    return;
  }
  const std::ptrdiff_t grain = std::max<std::ptrdiff_t>(16, (m + 15) / 16);
  pm::parallel_for(m, grain, block);
}

template void gemm_accumulate<float>(Matrix<float>&, const Matrix<float>&, Op, const Matrix<float>&, Op);
template void gemm_accumulate<double>(Matrix<double>&, const Matrix<double>&, Op, const Matrix<double>&, Op);

}  // namespace pm::ad
