#include "hexapilot/batch.hpp"

#include <algorithm>
#include <atomic>
#include <exception>
#include <mutex>
#include <stdexcept>
#include <string>
#include <thread>

#include "hexapilot/lanes.hpp"
#include "thread_pool.hpp"

namespace hexapilot {

int detail::pool_threads(int threads, int jobs) {
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return std::max(1, std::min(threads, jobs));
}

void detail::run_pool(int threads, const std::function<void()>& work) {
  std::exception_ptr error;
  std::mutex error_mutex;
  auto guarded = [&] {
    try {
      work();
    } catch (...) {
      std::lock_guard<std::mutex> lock(error_mutex);
      if (!error) error = std::current_exception();
    }
  };
  if (threads <= 1) {
    guarded();
  } else {
    std::vector<std::thread> pool;
    pool.reserve(threads);
    for (int t = 0; t < threads; ++t) pool.emplace_back(guarded);
    for (std::thread& th : pool) th.join();
  }
  if (error) std::rethrow_exception(error);
}

int batch_kernel(int lanes, int n_rows, bool augmented) {
  if (augmented || lanes == kScalar) return kScalar;
  if (lanes == kLanesBest) {
    const int w = best_lane_width();
    return n_rows >= w ? w : kScalar;  // fewer rows than lanes: the scalar loop is faster
  }
  if (!lane_width_supported(lanes))
    throw std::invalid_argument("lane width " + std::to_string(lanes) + " (" + lane_isa(lanes) +
                                ") is not supported by this CPU; best is " +
                                std::to_string(best_lane_width()));
  return lanes;
}

BatchResult simulate_batch(const Platform& plant, const Platform& model, ControllerKind kind,
                           const Trajectory& trajectory, const double* genes, int n_rows,
                           const LoopSettings& settings, int threads, int lanes) {
  return simulate_batch(plant, model, kind, Adaptation(), trajectory, genes, n_rows, settings, threads,
                        lanes);
}

BatchResult simulate_batch(const Platform& plant, const Platform& model, ControllerKind kind,
                           const Adaptation& prototype, const Trajectory& trajectory, const double* genes,
                           int n_rows, const LoopSettings& settings, int threads, int lanes) {
  validate_settings(settings);
  const int G0 = gene_count(kind), G = G0 + adaptation_gene_count(prototype.kind);
  std::vector<Controller> controllers;
  controllers.reserve(n_rows);
  for (int i = 0; i < n_rows; ++i) {
    const double* row = genes + static_cast<size_t>(i) * G;
    const std::string where = "genes[" + std::to_string(i) + "]: ";
    const Gains g = gains_from_genes(kind, row);
    validate_gains(g, where);
    Adaptation ad = prototype;
    adaptation_from_genes(ad, row + G0);
    validate_adaptation(ad, g, model.params(), where);
    controllers.emplace_back(model, g, ad);
  }

  BatchResult out;
  // The lanes hold CTC and NCT; an augmented controller (adaptive.hpp) runs on the scalar loop.
  out.lanes = batch_kernel(lanes, n_rows, prototype.kind != Augmentation::none);
  if (out.lanes != kScalar) {
    simulate_lanes(plant, controllers, trajectory, settings, out.runs, threads, out.lanes);
    return out;
  }
  out.runs.resize(n_rows);
  // Work sharing by an atomic index: which thread runs a row changes, its result does not.
  std::atomic<int> next{0};
  detail::run_pool(detail::pool_threads(threads, n_rows), [&] {
    for (int i; (i = next.fetch_add(1)) < n_rows;)
      out.runs[i] = simulate(plant, controllers[i], trajectory, settings);
  });
  return out;
}

}  // namespace hexapilot
