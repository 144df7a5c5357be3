// The batches' one thread pool (batch.cpp): simulate_batch's scalar rows, simulate_lanes and the
// cueing batch (pipeline.cpp) all run their workers through it. Each worker claims its jobs from a
// shared counter of its own; the pool only starts the workers, joins them and hands back the first
// exception any of them threw.
#pragma once

#include <functional>

namespace hexapilot {
namespace detail {

// How many workers a batch of `jobs` jobs gets for a `threads` argument: threads <= 0 means every
// hardware thread; never more than the jobs, never fewer than one.
int pool_threads(int threads, int jobs);

// Runs `work` on `threads` threads (1: on the caller's thread, no thread started) and joins them;
// rethrows the first exception a worker threw (the others finish their work first).
void run_pool(int threads, const std::function<void()>& work);

}  // namespace detail
}  // namespace hexapilot
