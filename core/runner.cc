#include "core/runner.h"

#include <chrono>

namespace vp::core {
namespace {
using Clock = std::chrono::steady_clock;
double Seconds(Clock::duration d) { return std::chrono::duration<double>(d).count(); }
}  // namespace

void AppendMissionRecords(const Model& model, const EpisodeState& state,
                          std::vector<MissionRecord>* out) {
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    const UavState& u = state.uavs[i];
    MissionRecord r;
    r.episode = state.episode;
    r.uav = i;
    r.type = u.mission.type;
    r.outcome = u.status;
    r.collision = u.collision;
    r.partner = u.partner;
    r.pad = u.mission.pad;
    r.arrival_time_s = u.status == UavStatus::kSuccess ? u.end_step * model.config().dt : -1.0;
    r.boundary_exits = u.boundary_exits;
    r.min_clearance_m = u.min_clearance;
    r.reward = u.episode_reward;
    out->push_back(r);
  }
}

RunResult RunEpisodes(const Model& model, Controller* controller, const RunOptions& options,
                      StepObserver* observer, const ProgressFn& progress) {
  RunResult out;
  EpisodeState state, before;
  StepResult result;
  std::vector<Vec3> actions(model.config().num_uavs, Vec3::Zero());
  // An edge controller's commands cross the edge link (core/link.h); an onboard one's apply
  // at once (its delayed view of the others is in the state, core::WorldView::UpdateAsSeenBy).
  const bool edge = controller->placement() == Placement::kEdge;
  std::vector<Vec3> delivered;
  std::vector<MissionRecord> episode_missions;
  const auto t_start = Clock::now();

  for (std::int64_t k = 0; k < options.episodes; ++k) {
    ResetEpisode(model, options.seed, options.first_episode + k, &state);
    controller->BeginEpisode(model, state);
    if (observer) observer->BeginEpisode(model, state);
    while (!state.done) {
      const auto t0 = Clock::now();
      for (Vec3& a : actions) a.setZero();
      controller->Act(model, state, nullptr, &actions);
      const auto t1 = Clock::now();
      if (observer) before = state;
      const std::vector<Vec3>* applied = &actions;
      if (edge && state.link.enabled()) {
        state.link.DeliverCommands(state, actions, &delivered);
        applied = &delivered;
      }
      Step(model, *applied, &state, &result);
      const auto t2 = Clock::now();
      out.controller_time_s += Seconds(t1 - t0);
      out.sim_time_s += Seconds(t2 - t1);
      ++out.env_steps;
      for (std::uint8_t e : result.limit_exceeded) out.limit_exceeded_steps += e;
      if (observer) observer->OnStep(model, before, actions, result, state);
    }
    controller->EndEpisode(model, state);
    if (observer) observer->EndEpisode(model, state);
    out.non_finite_actions += state.non_finite_actions;
    double total = 0.0;
    for (const UavState& u : state.uavs) total += u.episode_reward;
    episode_missions.clear();
    AppendMissionRecords(model, state, &episode_missions);
    if (options.on_episode) options.on_episode(episode_missions, total);
    if (options.keep_missions) {
      out.episode_rewards.push_back(total);
      out.missions.insert(out.missions.end(), episode_missions.begin(), episode_missions.end());
    }
    if (progress) progress(k + 1, options.episodes);
  }
  out.wall_time_s = Seconds(Clock::now() - t_start);
  return out;
}

}  // namespace vp::core
