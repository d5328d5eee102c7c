#pragma once
/// Runs a suite: every cell (controller x scenario variant) in blocks of seeded episodes,
/// shared across the ranks, gathered on rank 0 in a fixed order so that the numbers do not
/// depend on how many ranks ran them; then the tables of the output directory.

#include "apps/ranks/ranks.h"
#include "apps/bench/suite.h"
#include "core/controller.h"
#include "core/runner.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vp::bench {

using ranks::Ranks;

/// Makes a suite's controller (with its safety layer) for a model; throws io::ConfigError.
using ControllerFactory =
    std::function<std::unique_ptr<core::Controller>(const SuiteController&, const core::Model&)>;

/// Counts of the safety layer over a cell's UAV steps (summed over blocks; no timings).
struct SafetyCounts {
  std::int64_t uav_steps = 0;
  std::int64_t modified_actions = 0;  ///< the layer changed the command (interventions)
  std::int64_t fallbacks = 0;
  std::int64_t infeasible = 0;
  std::int64_t solver_calls = 0;
};

/// One row of cells.csv.
struct Cell {
  int variant = 0;     ///< index into Suite::variants
  int controller = 0;  ///< index into Suite::controllers
  std::int64_t episodes = 0;  ///< episodes [0, episodes) of the suite's seed
  core::RunResult run;  ///< missions of all blocks, in episode order (a multi-seed row: of all its runs, run by run)
  /// A multi-seed row: per run (training seed), its missions in episode order; else empty.
  std::vector<core::RunResult> runs;
  bool has_safety = false;
  SafetyCounts safety;
};

struct BenchOptions {
  bool progress = true;          ///< the progress line on stderr (rank 0)
  int bootstrap_replicates = 2000;  ///< paired.csv's and the multi-seed rows' bootstrap resamples
};

/// The cells in output order: per variant, its controllers in suite order.
std::vector<Cell> PlanCells(const Suite& suite);

/// Flies every cell; rank 0 returns them complete, other ranks return an empty vector. The
/// episode blocks go to whichever rank is free next; the numbers do not depend on which ran.
/// `units_per_rank` (rank 0, if given): how many blocks each rank ran.
std::vector<Cell> RunBench(const Suite& suite, const ControllerFactory& factory, Ranks& ranks,
                           const BenchOptions& options, std::vector<std::size_t>* units_per_rank = nullptr);

/// The version of cells.csv this build writes, its first column "schema_version" in every row
/// (files without the column are version 1; scripts/bench-figures.py reads 1 to this one).
inline constexpr int kCellsCsvSchemaVersion = 2;

/// cells.csv: schema_version first, fixed columns, the multi-seed columns (seed_success_rates,
/// iqm, iqm_lo, iqm_hi: empty for an ordinary row), timing columns (wall_time_s,
/// env_steps_per_s) last. `replicates`: resamples of the IQM's stratified bootstrap.
void WriteCellsCsv(const Suite& suite, const std::vector<Cell>& cells, const std::string& path,
                   int replicates = 2000);

/// A run's score in a cell: its success rate over its missions of episodes [0, episodes)
/// (all of them when episodes < 0). Per run of a multi-seed cell, or the one run of another.
std::vector<double> RunSuccessRates(const Cell& cell, std::int64_t episodes = -1);
/// cells.json: the same cells with the full summary of `vertiport run` (rates with intervals,
/// arrival distribution, structure breakdown) and every arrival time.
void WriteCellsJson(const Suite& suite, const std::vector<Cell>& cells, const std::string& path);
/// paired.csv: per variant, every pair of its controllers on the same missions. A pair with a
/// multi-seed row compares success fractions over its runs per mission (no McNemar counts); a
/// pair of two multi-seed rows also has P(A > B) over their runs with its bootstrap interval.
void WritePairedCsv(const Suite& suite, const std::vector<Cell>& cells, int replicates,
                    const std::string& path);

/// Names of the timing columns of cells.csv (the only ones that may differ between runs).
const std::vector<std::string>& TimingColumns();

}  // namespace vp::bench
