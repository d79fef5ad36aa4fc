#pragma once

// Per-call measurement for palm's Google Benchmark executables.
//
// Include this header in exactly ONE translation unit of a benchmark binary: it replaces malloc and
// friends (glibc) and the global operator new/delete with versions that count allocations (a
// relaxed atomic increment each), so that every benchmark can report how many heap allocations one
// call made, including those of C libraries.
//
// CallStats times each call individually with steady_clock and reports, as user counters:
//   p50_us, p99_us, max_us   quantiles of the per-call wall time (includes ~1 clock read, see
//                            BM_ClockOverhead in each binary)
//   allocs_per_iter          heap allocations inside the measured calls, divided by the calls
//   samples                  the number of calls the quantiles come from
// Google Benchmark's own real_time/cpu_time (mean over all iterations) stay in the output too.

#include <benchmark/benchmark.h>
#include <malloc.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>
#include <vector>

#include "palm/common/counting_allocator.h"  // defines the allocation functions of this binary
#include "palm/common/quantile.h"

namespace palm::bench {

/// Heap allocations of the whole process so far (palm/common/counting_allocator.h).
inline std::uint64_t Allocations() {
  return core::alloc::Process();
}

inline std::int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

/// Per-call timing and allocation counting for one benchmark run.
class CallStats {
 public:
  /// At most `capacity` calls are kept for the quantiles (the first ones); the buffer is allocated
  /// here, before the timed loop.
  explicit CallStats(benchmark::State& state, std::size_t capacity = std::size_t{1} << 20)
      : state_(state) {
    samples_.reserve(capacity);
  }
  CallStats(const CallStats&) = delete;
  CallStats& operator=(const CallStats&) = delete;

  /// Runs f() once, timing it and counting the allocations it makes.
  template <class F>
  void Measure(F&& f) {
    const std::uint64_t a0 = Allocations();
    const std::int64_t t0 = NowNs();
    f();
    const std::int64_t t1 = NowNs();
    allocations_ += Allocations() - a0;
    ++calls_;
    if (samples_.size() < samples_.capacity()) samples_.push_back(static_cast<float>(t1 - t0));
  }

  /// Records a duration measured by the caller (e.g. a round trip), in ns.
  void Record(std::int64_t ns, std::uint64_t allocations = 0) {
    allocations_ += allocations;
    ++calls_;
    if (samples_.size() < samples_.capacity()) samples_.push_back(static_cast<float>(ns));
  }

  /// Writes the counters; call once after the loop.
  void Publish() {
    if (samples_.empty()) return;
    std::sort(samples_.begin(), samples_.end());
    auto q = [this](double p) { return core::QuantileOfSorted(samples_, p) * 1e-3; };
    state_.counters["p50_us"] = q(0.50);
    state_.counters["p99_us"] = q(0.99);
    state_.counters["max_us"] = static_cast<double>(samples_.back()) * 1e-3;
    state_.counters["allocs_per_iter"] =
        static_cast<double>(allocations_) / static_cast<double>(std::max<std::uint64_t>(1, calls_));
    state_.counters["samples"] = static_cast<double>(samples_.size());
  }

 private:
  benchmark::State& state_;
  std::vector<float> samples_;
  std::uint64_t allocations_ = 0;
  std::uint64_t calls_ = 0;
};

}  // namespace palm::bench

namespace palm::bench {

/// The cost of the measurement itself (two clock reads and the bookkeeping), to read the
/// quantiles of the fastest benchmarks against.
inline void BM_ClockOverhead(benchmark::State& state) {
  CallStats stats(state);
  for (auto _ : state) stats.Measure([] {});
  stats.Publish();
}

}  // namespace palm::bench
