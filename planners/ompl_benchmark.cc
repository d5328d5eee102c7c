#include "planners/ompl_benchmark.h"

#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "base/format.h"
#include "base/rng.h"
#include "core/simulator.h"
#include "planners/ompl_internal.h"

#include <ompl/base/ProblemDefinition.h>
#include <ompl/config.h>
#include <ompl/control/SimpleSetup.h>
#include <ompl/tools/benchmark/Benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace vp::planners {
namespace {

using namespace ompl_internal;

constexpr int kKinds = 4;
const char* const kKindNames[kKinds] = {"landing", "takeoff", "landing+nce", "takeoff+nce"};

struct Query {
  PlanRequest request;
  int kind = 0;
};

// Query j: see the header. Episodes j, j + n, j + 2n, ... are tried until one has a UAV of the
// wanted mission type whose start is clear.
std::vector<Query> MakeQueries(const core::Model& model, const PlannerBenchmarkOptions& options,
                               const OmplConfig& config, const SpaceTimeChecker& checker) {
  const core::ScenarioConfig& c = model.config();
  const int max_steps = std::min(static_cast<int>(std::lround(config.plan_horizon_s / c.dt)), c.horizon_steps);
  std::vector<Query> queries;
  core::EpisodeState state;
  core::StepResult step;
  for (int j = 0; j < options.queries; ++j) {
    Query q;
    q.kind = j % kKinds;
    const core::MissionType type = q.kind % 2 == 0 ? core::MissionType::kLanding : core::MissionType::kTakeoff;
    const bool with_nces = q.kind >= 2;
    bool found = false;
    for (int attempt = 0; attempt < 1000 && !found; ++attempt) {
      core::ResetEpisode(model, options.seed, j + static_cast<std::int64_t>(attempt) * options.queries, &state);
      // One step with every UAV hovering reveals the NCE velocities.
      core::Step(model, std::vector<Vec3>(state.uavs.size(), Vec3::Zero()), &state, &step);
      for (const core::UavState& u : state.uavs) {
        if (u.mission.type != type || !u.active()) continue;
        PlanRequest& r = q.request;
        r = PlanRequest{};
        r.p = u.p;
        r.v = u.v;
        r.max_steps = max_steps;
        r.mission = u.mission;
        if (with_nces) {
          for (const core::NceState& nce : state.nces) {
            MovingSphere s;
            s.p0 = nce.p;
            s.v0 = nce.v;
            s.threshold = model.uav_nce_threshold();
            s.margin = config.nce_margin;
            s.inflation_rate = config.nce_inflation_rate;
            s.inflation_max = config.nce_inflation_max;
            r.obstacles.spheres.push_back(s);
          }
        }
        r.seed = core::DeriveSeed(options.seed, static_cast<std::uint64_t>(j), 0xBE4C);
        if (checker.IsValid(r.p, 0, r.obstacles, 0)) {
          found = true;
          break;
        }
      }
    }
    if (!found) {
      throw io::ConfigError("plan-bench: no " + std::string(kKindNames[q.kind]) + " query found for run " +
                            std::to_string(j) + " (scenario '" + c.name + "')");
    }
    queries.push_back(std::move(q));
  }
  return queries;
}

double Property(const ompl::tools::Benchmark::RunProperties& run, const std::string& key, double fallback) {
  const auto it = run.find(key);
  return it == run.end() || it->second.empty() ? fallback : std::stod(it->second);
}

}  // namespace

PlannerBenchmarkReport RunPlannerBenchmark(const core::Model& model, const PlannerBenchmarkOptions& options) {
  if (options.planners.empty()) throw io::ConfigError("--planners: no planner given");
  if (options.queries <= 0) throw io::ConfigError("--queries: value " + std::to_string(options.queries) + " must be > 0");
  if (!(options.time_s > 0.0) || !std::isfinite(options.time_s)) {
    std::ostringstream v;
    v << options.time_s;
    throw io::ConfigError("--time: value " + v.str() + " must be > 0");
  }
  for (const std::string& name : options.planners) {
    const auto& known = KnownOmplPlanners();
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      throw io::ConfigError("--planners: unknown planner '" + name + "' (known: " + KnownOmplPlannersText() + ")");
    }
  }
  OmplConfig config = options.config;
  config.Validate();
  const auto t0 = std::chrono::steady_clock::now();
  EnsureOmplSeeded(config.ompl_seed);

  const Margins margins = MarginsOf(model, config);
  const geometry::StructureOccupancy occupancy(model.structure(), CheckerOccupancyOptions(model, margins));
  const SpaceTimeChecker checker(model, occupancy, margins);
  const std::vector<Query> queries = MakeQueries(model, options, config, checker);

  auto ctx = std::make_shared<QueryContext>();
  LoadQuery(queries.front().request, model, config, checker, ctx.get());
  const oc::SpaceInformationPtr si = MakeSpaceInformation(ctx, queries.front().request.max_steps);
  oc::SimpleSetup setup(si);
  ob::ScopedState<> start(si);
  SetState(start.get(), queries.front().request.p, queries.front().request.v, 0);
  setup.setStartState(start);
  setup.setGoal(MakeGoal(si, ctx));
  const ob::ProblemDefinitionPtr pdef = setup.getProblemDefinition();
  pdef->setOptimizationObjective(MakeDurationObjective(si, config.stop_on_first_solution));

  ompl::tools::Benchmark benchmark(setup, "vertiport_" + model.config().name);
  benchmark.addExperimentParameter("scenario", "TEXT", model.config().name);
  benchmark.addExperimentParameter("queries", "INTEGER", std::to_string(options.queries));
  benchmark.addExperimentParameter("query_seed", "INTEGER", std::to_string(options.seed));
  PlannerBenchmarkReport report;
  for (std::size_t i = 0; i < options.planners.size(); ++i) {
    config.planner = options.planners[i];
    benchmark.addPlanner(MakePlanner(si, config, static_cast<std::uint32_t>(i + 1)));
    PlannerBenchmarkRow row;
    row.planner = options.planners[i];
    row.by_kind.assign(kKinds, {0, 0});
    report.rows.push_back(row);
  }
  config.planner = options.planners.front();

  int planner_index = -1;
  int run = 0;
  std::vector<std::vector<double>> times(report.rows.size()), durations(report.rows.size()),
      clearances(report.rows.size());
  benchmark.setPlannerSwitchEvent([&](const ob::PlannerPtr&) {
    ++planner_index;
    run = 0;
  });
  benchmark.setPreRunEvent([&](const ob::PlannerPtr& planner) {
    const PlanRequest& r = queries[run].request;
    LoadQuery(r, model, config, checker, ctx.get());
    ob::ScopedState<> s(si);
    SetState(s.get(), r.p, r.v, 0);
    pdef->clearStartStates();
    pdef->addStartState(s);
    pdef->setGoal(MakeGoal(si, ctx));
    ReseedPlanner(planner, static_cast<std::uint32_t>(core::DeriveSeed(r.seed, planner_index)) | 1u);
  });
  benchmark.setPostRunEvent([&](const ob::PlannerPtr&, ompl::tools::Benchmark::RunProperties& props) {
    const Query& q = queries[run];
    PlannerBenchmarkRow& row = report.rows[planner_index];
    props["query INTEGER"] = std::to_string(run);
    props["landing BOOLEAN"] = q.kind % 2 == 0 ? "1" : "0";
    props["nce predictions BOOLEAN"] = q.kind >= 2 ? "1" : "0";
    ++row.runs;
    ++row.by_kind[q.kind].second;
    times[planner_index].push_back(Property(props, "time REAL", options.time_s));
    if (pdef->hasExactSolution()) {
      std::string error;
      const Trajectory t = ReplayPath(*pdef->getSolutionPath()->as<oc::PathControl>(), *ctx, &error);
      props["replay valid BOOLEAN"] = t.empty() ? "0" : "1";
      if (!t.empty()) {
        double clearance = 1e300;
        for (std::size_t k = 0; k < t.p.size(); ++k) {
          clearance = std::min(clearance, checker.Clearance(t.p[k], t.start_step + int(k), q.request.obstacles));
        }
        const double duration = t.a.size() * model.config().dt;
        props["path duration REAL"] = std::to_string(duration);
        props["min clearance REAL"] = std::to_string(clearance);
        ++row.solved;
        ++row.by_kind[q.kind].first;
        durations[planner_index].push_back(duration);
        clearances[planner_index].push_back(clearance);
      }
    } else if (pdef->hasApproximateSolution()) {
      ++row.approximate;
    }
    ++run;
  });

  const ompl::tools::Benchmark::Request request(options.time_s, 4096.0, static_cast<unsigned>(options.queries),
                                                0.05, /*displayProgress=*/false, /*saveConsoleOutput=*/false,
                                                /*simplify=*/false);
  benchmark.benchmark(request);

  for (std::size_t i = 0; i < report.rows.size(); ++i) {
    report.rows[i].time_s = core::Describe(times[i]);
    report.rows[i].path_duration_s = core::Describe(durations[i]);
    report.rows[i].clearance_m = core::Describe(clearances[i]);
  }
  std::ostringstream text;
  if (!benchmark.saveResultsToStream(text)) {
    throw std::runtime_error("plan-bench: OMPL could not write the benchmark log '" + options.out + "'");
  }
  // Debian's OMPL 1.5.2 defines OMPL_VERSION as "": restore the version line the log starts with.
  std::string log = text.str();
  const std::string empty_version = "OMPL version \n";
  if (log.compare(0, empty_version.size(), empty_version) == 0) {
    log.replace(0, empty_version.size(), "OMPL version " + std::to_string(OMPL_MAJOR_VERSION) + "." +
                                             std::to_string(OMPL_MINOR_VERSION) + "." +
                                             std::to_string(OMPL_PATCH_VERSION) + "\n");
  }
  io::WriteFileAtomically(options.out, log);
  report.wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return report;
}

std::string FormatBenchmarkTable(const PlannerBenchmarkReport& report, const PlannerBenchmarkOptions& options) {
  std::ostringstream out;
  out << io::Format("%d queries per planner, %.3g s per run; solved = exact solutions only\n",
                options.queries, options.time_s);
  out << io::Format("%-8s %6s %7s %6s %9s %9s %10s %10s %9s %9s", "planner", "runs", "solved",
                "approx", "t p50 s", "t p95 s", "dur p50 s", "dur p95 s", "clr min m", "clr p50 m");
  for (const char* k : kKindNames) {
    out << io::Format(" %12s", k);
  }
  out << "\n";
  for (const PlannerBenchmarkRow& r : report.rows) {
    const double pct = r.runs > 0 ? 100.0 * r.solved / r.runs : 0.0;
    out << io::Format("%-8s %6d %6.1f%% %6d %9.4f %9.4f %10.1f %10.1f %9.3f %9.3f", r.planner.c_str(),
                  r.runs, pct, r.approximate, r.time_s.median, r.time_s.p95, r.path_duration_s.median,
                  r.path_duration_s.p95, r.clearance_m.min, r.clearance_m.median);
    for (const auto& [solved, runs] : r.by_kind) {
      out << io::Format(" %7d/%-4d", solved, runs);
    }
    out << "\n";
  }
  return out.str();
}

}  // namespace vp::planners
