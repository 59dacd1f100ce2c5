// The one file that speaks TBB (STYLE.md habit 9).
//
// parallel_for splits [0, n) into chunks of at most `grain` items with a fixed, thread-count
// independent partition (TBB's simple_partitioner), so work that writes disjoint outputs gives
// the same bits with 1 or 2 threads. Below `grain` items everything runs inline on the caller's
// thread, which keeps tiny tensors serial and free of scheduling cost.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <span>

namespace pm {

using RangeFn = std::function<void(std::ptrdiff_t begin, std::ptrdiff_t end)>;

void parallel_for_impl(std::ptrdiff_t n, std::ptrdiff_t grain, const RangeFn& fn);

template <class F>
void parallel_for(std::ptrdiff_t n, std::ptrdiff_t grain, F&& fn) {
  if (n <= 0) return;
  if (n <= grain) {
    fn(std::ptrdiff_t{0}, n);
    return;
  }
  parallel_for_impl(n, grain, RangeFn(std::forward<F>(fn)));
}

// Runs the tasks concurrently when threads are free (each may use parallel_for inside; idle
// threads steal from any of them), one after the other in argument order otherwise. They must
// write disjoint outputs; the result is then the same whatever the thread count.
void parallel_invoke_impl(std::span<const std::function<void()>> tasks);

template <class... F>
void parallel_invoke(F&&... tasks) {
  const std::function<void()> list[] = {std::function<void()>(std::forward<F>(tasks))...};
  parallel_invoke_impl(list);
}

// Runs `fn` so that a thread waiting inside it (at the end of a nested parallel_for) only takes
// work spawned inside `fn`, never an unrelated task of an outer parallel loop. Wrap the body of
// an outer loop whose iterations take locks (Gmsh's, a model cache's): otherwise a thread that
// holds the lock could start another iteration on its own stack and wait for itself.
void isolate(const std::function<void()>& fn);

// Limits the number of worker threads for the lifetime of the object (CLI --threads).
// threads <= 0 keeps TBB's default (all cores).
class ThreadLimit {
public:
  explicit ThreadLimit(int threads);
  ~ThreadLimit();
  ThreadLimit(const ThreadLimit&) = delete;
  ThreadLimit& operator=(const ThreadLimit&) = delete;

private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// The number of threads parallel_for may use right now.
int max_threads();

}  // namespace pm
