#include "common/parallel.h"

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>
#include <tbb/task_arena.h>

namespace pm {

void parallel_for_impl(std::ptrdiff_t n, std::ptrdiff_t grain, const RangeFn& fn) {
  tbb::parallel_for(
      tbb::blocked_range<std::ptrdiff_t>(0, n, grain < 1 ? 1 : grain),
      [&](const tbb::blocked_range<std::ptrdiff_t>& r) { fn(r.begin(), r.end()); },
      tbb::simple_partitioner());
}

void parallel_invoke_impl(std::span<const std::function<void()>> tasks) {
  tbb::parallel_for(std::size_t{0}, tasks.size(), [&](std::size_t i) { tasks[i](); });
}

void isolate(const std::function<void()>& fn) { tbb::this_task_arena::isolate(fn); }

struct ThreadLimit::Impl {
  std::unique_ptr<tbb::global_control> control;
};

ThreadLimit::ThreadLimit(int threads) : impl_(std::make_unique<Impl>()) {
  if (threads > 0)
    impl_->control = std::make_unique<tbb::global_control>(
        tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
}

ThreadLimit::~ThreadLimit() = default;

int max_threads() {
  return static_cast<int>(
      tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism));
}

}  // namespace pm
