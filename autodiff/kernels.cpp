#include "autodiff/kernels.h"

#include <vector>

namespace pm::ad::detail {

Broadcast broadcast_shapes(const char* op, Index ar, Index ac, Index br, Index bc) {
  auto axis = [&](Index x, Index y, Index& out) {
    if (x == y || y == 1) out = x;
    else if (x == 1) out = y;
    else
      throw_shape_error(op, "cannot broadcast " + shape_string(ar, ac) + " with " + shape_string(br, bc));
  };
  Broadcast s{};
  axis(ar, br, s.rows);
  axis(ac, bc, s.cols);
  s.a_row_step = (ar == s.rows && s.rows != 1) ? 1 : 0;
  s.a_col_step = (ac == s.cols && s.cols != 1) ? 1 : 0;
  s.b_row_step = (br == s.rows && s.rows != 1) ? 1 : 0;
  s.b_col_step = (bc == s.cols && s.cols != 1) ? 1 : 0;
  return s;
}

template <class T>
T deterministic_sum(const T* data, Index n) {
  constexpr Index chunk = element_grain;
  if (n <= chunk) return Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>(data, n).sum();
  const Index chunks = (n + chunk - 1) / chunk;
  std::vector<T> partial(static_cast<std::size_t>(chunks));
  pm::parallel_for(chunks, 1, [&](std::ptrdiff_t b, std::ptrdiff_t e) {
    for (std::ptrdiff_t c = b; c < e; ++c) {
      const Index begin = c * chunk, len = std::min(chunk, n - begin);
      partial[static_cast<std::size_t>(c)] =
          Eigen::Map<const Eigen::Matrix<T, Eigen::Dynamic, 1>>(data + begin, len).sum();
    }
  });
  T total = 0;
  for (T v : partial) total += v;
  return total;
}

template float deterministic_sum<float>(const float*, Index);
template double deterministic_sum<double>(const double*, Index);

}  // namespace pm::ad::detail
