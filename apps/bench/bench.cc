#include "apps/bench/bench.h"

#include "apps/bench/aggregate_stats.h"
#include "apps/bench/paired_stats.h"
#include "base/atomic_file.h"
#include "base/format.h"
#include "base/rng.h"
#include "core/metrics.h"
#include "core/run_directory.h"
#include "geometry/vertiport_structure.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <map>
#include <stdexcept>

namespace vp::bench {
namespace {

// A block of episodes of one cell: what a rank runs with a freshly made controller, so that a
// block's result never depends on which blocks ran before it in the same process.
struct Unit {
  int cell = 0;
  int run = 0;  ///< the run (training seed) of a multi-seed row; 0 otherwise
  std::int64_t first_episode = 0;
  std::int64_t episodes = 0;
};

// Per cell, per run (one unless a multi-seed row), its blocks in episode order.
std::vector<Unit> PlanUnits(const Suite& suite, const std::vector<Cell>& cells) {
  std::vector<Unit> units;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const std::int64_t n = cells[i].episodes;
    const int runs = suite.controllers[cells[i].controller].runs();
    for (int r = 0; r < runs; ++r) {
      for (std::int64_t first = 0; first < n; first += suite.block_episodes) {
        units.push_back({static_cast<int>(i), r, first, std::min(suite.block_episodes, n - first)});
      }
    }
  }
  return units;
}

// "bench: 12/145 cells, 340/5220 episodes, 45.2 episodes/s, 2m10s left". With several ranks,
// rank 0 counts what all ranks have started (the queue hands out blocks in order).
class ProgressLine {
 public:
  ProgressLine(bool enabled, const Ranks& ranks, const std::vector<Unit>& units)
      : enabled_(enabled), tty_(::isatty(STDERR_FILENO)), ranks_(ranks), units_(units),
        start_(Clock::now()), last_(start_) {
    for (const Unit& u : units) total_episodes_ += u.episodes;
    total_cells_ = units.empty() ? 0 : units.back().cell + 1;
  }

  /// `done` units [0, done) have been started or finished (all of them when one process).
  void Update(std::size_t done) {
    if (!enabled_) return;
    const auto now = Clock::now();
    const bool last = done == units_.size();
    // On a terminal the line redraws in place; in a log, one line every 30 s and the last.
    if (!tty_ && !last && std::chrono::duration<double>(now - last_).count() < 30.0) return;
    last_ = now;
    std::int64_t episodes = 0;
    for (std::size_t u = 0; u < done; ++u) episodes += units_[u].episodes;
    const int cells = done == 0 ? 0 : done == units_.size() ? total_cells_ : units_[done].cell;
    const double s = std::chrono::duration<double>(now - start_).count();
    const double rate = s > 0 ? episodes / s : 0.0;
    const double left = rate > 0 ? (total_episodes_ - episodes) / rate : 0.0;
    const std::string how = ranks_.size() > 1 ? io::Format(" (started, %d ranks)", ranks_.size()) : std::string();
    std::fprintf(stderr, "%sbench: %d/%d cells, %lld/%lld episodes%s, %.1f episodes/s, %dm%02ds left%s",
                 tty_ ? "\r" : "", cells, total_cells_, (long long)episodes, (long long)total_episodes_,
                 how.c_str(), rate, int(left) / 60, int(left) % 60, tty_ && !last ? "" : "\n");
    std::fflush(stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  bool enabled_, tty_;
  const Ranks& ranks_;
  const std::vector<Unit>& units_;
  std::int64_t total_episodes_ = 0;
  int total_cells_ = 0;
  Clock::time_point start_, last_;
};

// A unit's result as JSON (CBOR on the wire): integers and doubles round-trip exactly.
nlohmann::json UnitToJson(std::size_t index, const core::RunResult& run, bool has_safety,
                          const SafetyCounts& s) {
  nlohmann::json m = nlohmann::json::array();
  for (const core::MissionRecord& r : run.missions) {
    m.push_back({r.episode, r.uav, int(r.type), int(r.outcome), int(r.collision), r.partner,
                 r.arrival_time_s, r.boundary_exits, r.min_clearance_m, r.reward, r.pad});
  }
  return {{"unit", index},
          {"missions", std::move(m)},
          {"episode_rewards", run.episode_rewards},
          {"counters", {run.env_steps, run.non_finite_actions, run.limit_exceeded_steps}},
          {"times", {run.wall_time_s, run.sim_time_s, run.controller_time_s}},
          {"safety", {has_safety, s.uav_steps, s.modified_actions, s.fallbacks, s.infeasible, s.solver_calls}}};
}

void AppendRun(const nlohmann::json& j, core::RunResult* out) {
  core::RunResult& run = *out;
  for (const auto& r : j.at("missions")) {
    core::MissionRecord m;
    m.episode = r[0].get<std::int64_t>();
    m.uav = r[1].get<int>();
    m.type = static_cast<core::MissionType>(r[2].get<int>());
    m.outcome = static_cast<core::UavStatus>(r[3].get<int>());
    m.collision = static_cast<core::CollisionKind>(r[4].get<int>());
    m.partner = r[5].get<int>();
    m.arrival_time_s = r[6].get<double>();
    m.boundary_exits = r[7].get<int>();
    m.min_clearance_m = r[8].get<double>();
    m.reward = r[9].get<double>();
    m.pad = r[10].get<int>();
    run.missions.push_back(m);
  }
  for (const auto& x : j.at("episode_rewards")) run.episode_rewards.push_back(x.get<double>());
  const auto& c = j.at("counters");
  run.env_steps += c[0].get<std::int64_t>();
  run.non_finite_actions += c[1].get<std::int64_t>();
  run.limit_exceeded_steps += c[2].get<std::int64_t>();
  const auto& t = j.at("times");
  run.wall_time_s += t[0].get<double>();
  run.sim_time_s += t[1].get<double>();
  run.controller_time_s += t[2].get<double>();
}

// A unit's result into its cell (and into its run's of a multi-seed row).
void AppendUnit(const nlohmann::json& j, int run_index, Cell* cell) {
  AppendRun(j, &cell->run);
  if (!cell->runs.empty()) AppendRun(j, &cell->runs.at(static_cast<std::size_t>(run_index)));
  const auto& s = j.at("safety");
  cell->has_safety = s[0].get<bool>();
  cell->safety.uav_steps += s[1].get<std::int64_t>();
  cell->safety.modified_actions += s[2].get<std::int64_t>();
  cell->safety.fallbacks += s[3].get<std::int64_t>();
  cell->safety.infeasible += s[4].get<std::int64_t>();
  cell->safety.solver_calls += s[5].get<std::int64_t>();
}

SafetyCounts ReadSafetyCounts(const nlohmann::json& stats, bool* has) {
  SafetyCounts s;
  *has = stats.contains("safety_stats");
  if (!*has) return s;
  const nlohmann::json& j = stats.at("safety_stats");
  s.uav_steps = j.value("uav_steps", std::int64_t{0});
  s.modified_actions = j.value("modified_actions", std::int64_t{0});
  s.fallbacks = j.value("fallbacks", std::int64_t{0});
  s.infeasible = j.value("infeasible", std::int64_t{0});
  s.solver_calls = j.value("solver_calls", std::int64_t{0});
  return s;
}

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

}  // namespace

std::vector<Cell> PlanCells(const Suite& suite) {
  std::vector<Cell> cells;
  for (std::size_t v = 0; v < suite.variants.size(); ++v) {
    for (std::size_t c = 0; c < suite.controllers.size(); ++c) {
      if (!suite.variants[v].all_controllers && !suite.controllers[c].sweeps) continue;
      Cell cell;
      cell.variant = static_cast<int>(v);
      cell.controller = static_cast<int>(c);
      const std::int64_t own = suite.controllers[c].sweep_episodes;
      cell.episodes = !suite.variants[v].all_controllers && own > 0 ? own : suite.variants[v].episodes;
      if (suite.controllers[c].multi_seed()) cell.runs.resize(suite.controllers[c].runs());
      cells.push_back(std::move(cell));
    }
  }
  return cells;
}

std::vector<Cell> RunBench(const Suite& suite, const ControllerFactory& factory, Ranks& ranks,
                           const BenchOptions& options, std::vector<std::size_t>* units_per_rank) {
  std::vector<Cell> cells = PlanCells(suite);
  const std::vector<Unit> units = PlanUnits(suite, cells);
  const geometry::VertiportStructure structure =
      geometry::VertiportStructure::Load(suite.variants.front().config.vertiport_file);
  std::map<int, core::Model> models;  // per variant, built when first needed
  auto model_of = [&](int variant) -> const core::Model& {
    auto it = models.find(variant);
    if (it == models.end()) it = models.emplace(variant, core::Model(suite.variants[variant].config, structure)).first;
    return it->second;
  };

  // Blocks go to whichever rank asks next (a shared counter), so a rank that drew cheap blocks
  // takes more of them; each block is independent, so who ran it does not change a number.
  ProgressLine progress(options.progress && ranks.root(), ranks, units);
  progress.Update(0);
  nlohmann::json mine = nlohmann::json::array();
  ranks.StartQueue(static_cast<long long>(units.size()));
  long long claimed = 0;
  for (long long u = ranks.NextItem(&claimed); u >= 0; u = ranks.NextItem(&claimed)) {
    progress.Update(static_cast<std::size_t>(claimed));
    const Unit& unit = units[u];
    const Cell& cell = cells[unit.cell];
    const core::Model& model = model_of(cell.variant);
    std::unique_ptr<core::Controller> controller = factory(suite.controllers[cell.controller].Run(unit.run), model);
    core::RunOptions run_options;
    run_options.episodes = unit.episodes;
    run_options.seed = suite.seed;
    run_options.first_episode = unit.first_episode;
    const core::RunResult run = core::RunEpisodes(model, controller.get(), run_options);
    nlohmann::json stats = nlohmann::json::object();
    controller->WriteStats(&stats);
    bool has_safety = false;
    const SafetyCounts safety = ReadSafetyCounts(stats, &has_safety);
    mine.push_back(UnitToJson(static_cast<std::size_t>(u), run, has_safety, safety));
  }
  ranks.EndQueue();
  progress.Update(units.size());

  const std::vector<std::string> parts = ranks.GatherToRoot(
      [&] { const std::vector<std::uint8_t> b = nlohmann::json::to_cbor(mine); return std::string(b.begin(), b.end()); }());
  if (!ranks.root()) return {};
  // Merge in unit order (a cell's blocks in episode order), whichever rank ran them.
  std::vector<nlohmann::json> by_unit(units.size());
  if (units_per_rank) units_per_rank->clear();
  for (const std::string& part : parts) {
    nlohmann::json list = nlohmann::json::from_cbor(part);
    if (units_per_rank) units_per_rank->push_back(list.size());
    for (auto& j : list) {
      const std::size_t index = j.at("unit").get<std::size_t>();
      by_unit.at(index) = std::move(j);
    }
  }
  for (std::size_t u = 0; u < units.size(); ++u) {
    if (by_unit[u].is_null()) throw std::logic_error("bench: unit " + std::to_string(u) + " was not run");
    AppendUnit(by_unit[u], units[u].run, &cells[units[u].cell]);
  }
  return cells;
}

const std::vector<std::string>& TimingColumns() {
  static const std::vector<std::string> columns = {"wall_time_s", "env_steps_per_s"};
  return columns;
}

std::vector<double> RunSuccessRates(const Cell& cell, std::int64_t episodes) {
  auto rate = [episodes](const core::RunResult& run) {
    std::int64_t n = 0, ok = 0;
    for (const core::MissionRecord& m : run.missions) {
      if (episodes >= 0 && m.episode >= episodes) continue;
      ++n;
      ok += m.outcome == core::UavStatus::kSuccess;
    }
    return n > 0 ? double(ok) / double(n) : 0.0;
  };
  std::vector<double> rates;
  if (cell.runs.empty()) {
    rates.push_back(rate(cell.run));
  } else {
    for (const core::RunResult& run : cell.runs) rates.push_back(rate(run));
  }
  return rates;
}

void WriteCellsCsv(const Suite& suite, const std::vector<Cell>& cells, const std::string& path, int replicates) {
  io::AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "schema_version,controller,safety,axis,value,episodes,seed,missions,success_rate,collision_rate,timeout_rate,"
         "uav_uav_rate,uav_structure_rate,uav_nce_rate,success_ci_lo,success_ci_hi,collision_ci_lo,"
         "collision_ci_hi,timeout_ci_lo,timeout_ci_hi,arrival_mean_s,arrival_std_s,arrival_median_s,"
         "arrival_p5_s,arrival_p95_s,successes,collisions,timeouts,uav_uav,uav_structure,uav_nce,"
         "boundary_exits,min_clearance_m,mean_episode_reward,env_steps,safety_uav_steps,"
         "safety_interventions,safety_intervention_rate,safety_fallbacks,seed_success_rates,iqm,iqm_lo,iqm_hi";
  for (const std::string& c : TimingColumns()) out << ',' << c;
  out << '\n';
  for (const Cell& cell : cells) {
    const SuiteController& c = suite.controllers[cell.controller];
    const ScenarioVariant& v = suite.variants[cell.variant];
    const core::RunSummary s = core::Summarise(cell.run);
    const std::int64_t n = s.uav_missions;
    auto rate = [n](std::int64_t k) { return n > 0 ? double(k) / n : 0.0; };
    const core::Interval ok = core::WilsonInterval(s.successes, n);
    const core::Interval col = core::WilsonInterval(s.collisions, n);
    const core::Interval to = core::WilsonInterval(s.timeouts, n);
    const core::DistributionStats& a = s.arrival_time_s;
    out << kCellsCsvSchemaVersion << ',' << CsvField(c.controller) << ',' << CsvField(c.safety) << ',' << CsvField(v.axis) << ','
        << CsvField(v.value) << ',' << cell.episodes << ',' << suite.seed << ',' << n;
    out << io::Format(",%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", rate(s.successes), rate(s.collisions),
                      rate(s.timeouts), rate(s.uav_uav), rate(s.uav_structure), rate(s.uav_nce));
    out << io::Format(",%.6f,%.6f,%.6f,%.6f,%.6f,%.6f", ok.lo, ok.hi, col.lo, col.hi, to.lo, to.hi);
    out << io::Format(",%.4f,%.4f,%.4f,%.4f,%.4f", a.mean, a.std, a.median, a.p5, a.p95);
    out << io::Format(",%lld,%lld,%lld,%lld,%lld,%lld,%lld", (long long)s.successes, (long long)s.collisions,
                      (long long)s.timeouts, (long long)s.uav_uav, (long long)s.uav_structure,
                      (long long)s.uav_nce, (long long)s.boundary_violations);
    out << io::Format(",%.6f,%.4f,%lld", n > 0 ? s.min_clearance_m : 0.0, s.episode_reward.mean,
                      (long long)cell.run.env_steps);
    if (cell.has_safety) {
      const SafetyCounts& sc = cell.safety;
      out << io::Format(",%lld,%lld,%.6f,%lld", (long long)sc.uav_steps, (long long)sc.modified_actions,
                        sc.uav_steps > 0 ? double(sc.modified_actions) / sc.uav_steps : 0.0,
                        (long long)sc.fallbacks);
    } else {
      out << ",,,,";
    }
    if (!cell.runs.empty()) {
      // The runs' scores, their IQM and its stratified bootstrap interval (one stratum: the cell).
      const std::vector<double> rates = RunSuccessRates(cell);
      std::string list;
      for (const double r : rates) list += (list.empty() ? "" : ";") + io::Format("%.6f", r);
      const std::uint64_t seed = core::DeriveSeed(core::DeriveSeed(suite.seed, cell.variant, cell.controller), 2);
      const IntervalEstimate iqm = InterquartileMeanInterval({rates}, replicates, seed);
      out << ',' << list << io::Format(",%.6f,%.6f,%.6f", iqm.point, iqm.lo, iqm.hi);
    } else {
      out << ",,,,";
    }
    const double wall = cell.run.wall_time_s;
    out << io::Format(",%.3f,%.0f\n", wall, wall > 0 ? cell.run.env_steps / wall : 0.0);
  }
  file.Commit();
}

void WriteCellsJson(const Suite& suite, const std::vector<Cell>& cells, const std::string& path) {
  const geometry::VertiportStructure structure =
      geometry::VertiportStructure::Load(suite.variants.front().config.vertiport_file);
  nlohmann::json j;
  j["suite"] = suite.file;
  j["scenario"] = suite.scenario;
  j["seed"] = suite.seed;
  j["block_episodes"] = suite.block_episodes;
  j["timing_fields"] = {"wall_time_s", "env_steps_per_s", "sim_only_env_steps_per_s", "controller_time_s"};
  nlohmann::json& list = j["cells"] = nlohmann::json::array();
  for (const Cell& cell : cells) {
    const SuiteController& c = suite.controllers[cell.controller];
    const ScenarioVariant& v = suite.variants[cell.variant];
    const core::Model model(v.config, structure);
    nlohmann::json e;
    e["controller"] = c.controller;
    e["safety"] = c.safety;
    e["axis"] = v.axis;
    e["value"] = v.value;
    e["episodes"] = cell.episodes;
    e["seed"] = suite.seed;
    e["scenario"] = {{"uav_count", v.config.num_uavs},
                     {"nce_count", v.config.num_nces},
                     {"nce_speed", v.config.nce_speed},
                     {"link", {{"latency_ms", v.config.link.latency_ms},
                               {"jitter_ms", v.config.link.jitter_ms},
                               {"loss", v.config.link.loss}}}};
    core::WriteSummaryMetrics(cell.run, &model, &e);  // the metrics of `run`'s summary.json
    if (cell.has_safety) {
      e["safety_counts"] = {{"uav_steps", cell.safety.uav_steps},
                            {"modified_actions", cell.safety.modified_actions},
                            {"fallbacks", cell.safety.fallbacks},
                            {"infeasible", cell.safety.infeasible},
                            {"solver_calls", cell.safety.solver_calls}};
    }
    std::vector<double> arrivals;
    for (const core::MissionRecord& m : cell.run.missions) {
      if (m.outcome == core::UavStatus::kSuccess) arrivals.push_back(m.arrival_time_s);
    }
    e["arrival_times_s"] = arrivals;
    if (!cell.runs.empty()) {  // a multi-seed row: the counts above pool its runs
      e["policies"] = c.policies;
      e["seed_success_rates"] = RunSuccessRates(cell);
    }
    list.push_back(std::move(e));
  }
  io::WriteFileAtomically(path, j.dump(1) + "\n");
}

namespace {

// Per mission of episodes [0, episodes) of a cell: its episode and the fraction of the cell's
// runs that succeeded on it (0 or 1 for an ordinary row). Every run flew the same missions.
struct MissionFractions {
  std::vector<std::int64_t> episode;
  std::vector<int> uav;
  std::vector<double> fraction;
};

MissionFractions Fractions(const Cell& cell, std::int64_t episodes) {
  std::vector<const core::RunResult*> runs;
  if (cell.runs.empty()) runs.push_back(&cell.run);
  for (const core::RunResult& r : cell.runs) runs.push_back(&r);
  MissionFractions f;
  for (std::size_t r = 0; r < runs.size(); ++r) {
    std::size_t k = 0;
    for (const core::MissionRecord& m : runs[r]->missions) {
      if (m.episode >= episodes) break;  // missions are in episode order
      if (r == 0) {
        f.episode.push_back(m.episode);
        f.uav.push_back(m.uav);
        f.fraction.push_back(0.0);
      } else if (k >= f.episode.size() || f.episode[k] != m.episode || f.uav[k] != m.uav) {
        throw std::logic_error("bench: the runs of a multi-seed cell differ in missions");
      }
      f.fraction[k++] += m.outcome == core::UavStatus::kSuccess ? 1.0 : 0.0;
    }
    if (k != f.episode.size()) throw std::logic_error("bench: the runs of a multi-seed cell differ in missions");
  }
  for (double& x : f.fraction) x /= double(runs.size());
  return f;
}

}  // namespace

void WritePairedCsv(const Suite& suite, const std::vector<Cell>& cells, int replicates,
                    const std::string& path) {
  io::AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "axis,value,controller_a,safety_a,controller_b,safety_b,episodes,missions,success_a,"
         "success_b,difference,both_success,only_a,only_b,neither,mcnemar_exact_p,bootstrap_ci_lo,"
         "bootstrap_ci_hi,bootstrap_replicates,prob_improvement,prob_improvement_lo,prob_improvement_hi\n";
  for (std::size_t v = 0; v < suite.variants.size(); ++v) {
    std::vector<const Cell*> group;
    for (const Cell& c : cells) {
      if (c.variant == static_cast<int>(v)) group.push_back(&c);
    }
    std::uint64_t pair = 0;
    for (std::size_t i = 0; i < group.size(); ++i) {
      for (std::size_t k = i + 1; k < group.size(); ++k, ++pair) {
        // The episodes both flew: [0, min) of the same seed (missions are in episode order).
        const std::int64_t common = std::min(group[i]->episodes, group[k]->episodes);
        const SuiteController& ca = suite.controllers[group[i]->controller];
        const SuiteController& cb = suite.controllers[group[k]->controller];
        const ScenarioVariant& sv = suite.variants[v];
        const std::uint64_t pair_seed = core::DeriveSeed(suite.seed, v, pair);
        out << CsvField(sv.axis) << ',' << CsvField(sv.value) << ',' << CsvField(ca.controller) << ','
            << CsvField(ca.safety) << ',' << CsvField(cb.controller) << ',' << CsvField(cb.safety);
        if (!ca.multi_seed() && !cb.multi_seed()) {
          const auto& ma = group[i]->run.missions;
          const auto& mb = group[k]->run.missions;
          std::vector<bool> a, b;
          std::vector<std::int64_t> episode;
          for (std::size_t m = 0; m < ma.size() && ma[m].episode < common; ++m) {
            if (m >= mb.size() || ma[m].episode != mb[m].episode || ma[m].uav != mb[m].uav) {
              throw std::logic_error("bench: paired cells differ in missions");
            }
            a.push_back(ma[m].outcome == core::UavStatus::kSuccess);
            b.push_back(mb[m].outcome == core::UavStatus::kSuccess);
            episode.push_back(ma[m].episode);
          }
          const auto b_common = std::count_if(mb.begin(), mb.end(), [&](const core::MissionRecord& m) { return m.episode < common; });
          if (b_common != static_cast<std::ptrdiff_t>(a.size())) throw std::logic_error("bench: paired cells differ in missions");
          const PairedComparison r = ComparePaired(a, b, episode, replicates, pair_seed);
          const double n = r.missions > 0 ? double(r.missions) : 1.0;
          out << ',' << r.episodes << ',' << r.missions;
          out << io::Format(",%.6f,%.6f,%.6f,%lld,%lld,%lld,%lld,%.6g,%.6f,%.6f,%d",
                            (r.both + r.only_a) / n, (r.both + r.only_b) / n, r.difference,
                            (long long)r.both, (long long)r.only_a, (long long)r.only_b,
                            (long long)r.neither, r.p_value, r.ci_lo, r.ci_hi, r.replicates);
          out << ",,,\n";
          continue;
        }
        // A multi-seed row: success fractions over its runs per mission, no McNemar table.
        const MissionFractions fa = Fractions(*group[i], common);
        const MissionFractions fb = Fractions(*group[k], common);
        if (fa.episode != fb.episode || fa.uav != fb.uav) throw std::logic_error("bench: paired cells differ in missions");
        const PairedComparison r = ComparePairedFractions(fa.fraction, fb.fraction, fa.episode, replicates, pair_seed);
        double sa = 0.0, sb = 0.0;
        for (std::size_t m = 0; m < fa.fraction.size(); ++m) {
          sa += fa.fraction[m];
          sb += fb.fraction[m];
        }
        const double n = r.missions > 0 ? double(r.missions) : 1.0;
        out << ',' << r.episodes << ',' << r.missions;
        out << io::Format(",%.6f,%.6f,%.6f,,,,,,%.6f,%.6f,%d", sa / n, sb / n, r.difference, r.ci_lo, r.ci_hi,
                          r.replicates);
        if (ca.multi_seed() && cb.multi_seed()) {
          // P(A > B) over the runs' success rates on the common episodes, X's and Y's runs
          // resampled independently (one stratum: this cell).
          const IntervalEstimate p = ProbabilityOfImprovementInterval(
              {RunSuccessRates(*group[i], common)}, {RunSuccessRates(*group[k], common)}, replicates,
              core::DeriveSeed(pair_seed, 1));
          out << io::Format(",%.6f,%.6f,%.6f\n", p.point, p.lo, p.hi);
        } else {
          out << ",,,\n";
        }
      }
    }
  }
  file.Commit();
}

}  // namespace vp::bench
