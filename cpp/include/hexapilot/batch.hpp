// Batch evaluation: N gain vectors on one scenario, on a pool of threads. Each run is
// independent and deterministic, so the results do not depend on the number of threads.
#pragma once

#include <vector>

#include "hexapilot/loop.hpp"

namespace hexapilot {

struct BatchResult {
  std::vector<Metrics> runs;  // one per gene row
  int lanes = 0;              // the kernel that ran them: 0 the scalar loop, else the lane width
};

// Which kernel simulate_batch uses: kLanesBest (the default) the widest SIMD lanes this CPU runs
// (lanes.hpp) where they pay, kScalar simulate one run after another, or a lane width 2, 4 or 8
// (always the lanes).
//
// Where the lanes pay: a step of W lanes costs about as much whether its lanes hold runs or not
// (measured in bench/README.md: on AVX2, W = 4, one lane step of four runs costs about 1.8 scalar
// steps; on AVX-512, W = 8, about 2.3), so with fewer rows than W the block is mostly empty and
// the scalar loop is faster (one row: about x2 on AVX2). kLanesBest therefore takes the lanes only
// when there are at least W rows, and the scalar loop otherwise.
constexpr int kLanesBest = -1;
constexpr int kScalar = 0;
// The kernel simulate_batch runs n_rows rows on for a `lanes` argument (augmented controllers:
// always the scalar loop). Throws std::invalid_argument for a width this CPU cannot run.
int batch_kernel(int lanes, int n_rows, bool augmented);

// genes: N rows of gene_count(kind) values, row-major. Every row is validated first
// (InvalidParameter naming the row and the gene). threads <= 0: all hardware threads.
// The results do not depend on the threads; the lanes' equal the scalar path's to round-off.
BatchResult simulate_batch(const Platform& plant, const Platform& model, ControllerKind kind,
                           const Trajectory& trajectory, const double* genes, int n_rows,
                           const LoopSettings& settings, int threads = 0, int lanes = kLanesBest);

// The same for an augmented controller (adaptive.hpp): each row is gene_count(kind) outer-loop
// genes then adaptation_gene_count(prototype.kind) genes of the augmentation; the prototype's
// other fields (box, memberships, ...) are shared by every row. Augmented controllers run on the
// scalar loop whatever `lanes` says (the lanes hold CTC and NCT only).
BatchResult simulate_batch(const Platform& plant, const Platform& model, ControllerKind kind,
                           const Adaptation& prototype, const Trajectory& trajectory, const double* genes,
                           int n_rows, const LoopSettings& settings, int threads = 0, int lanes = kLanesBest);

}  // namespace hexapilot
