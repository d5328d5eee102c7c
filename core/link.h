#pragma once
/// The vertiport edge link: the edge server relays what each UAV knows of the
/// others, and a controller that runs at the edge sends its commands over the same link. Its
/// parameters are the scenario's `link: {latency_ms, jitter_ms, loss}` (core::LinkConfig).
///
/// The model, per episode (one EdgeLink in every EpisodeState, driven by the simulator):
/// - Updates (edge -> UAV). After every step s the edge broadcasts its picture of every UAV and
///   NCE at step s (positions, velocities, which UAVs are still flying). UAV i receives it
///   after its own delay, or never (lost). At step t a UAV holds the newest update it has
///   received (the one from the largest s; an older one arriving late is ignored) and nothing
///   in between: hold, no interpolation or extrapolation. At t = 0 every UAV knows the
///   initial state. An onboard controller sees its own UAV fresh and everything else as held
///   (WorldView::UpdateAsSeenBy, AppendAgentObservation).
/// - Commands (edge -> UAV), only for edge controllers (the runner sends them): the command
///   computed at step t from the current state reaches UAV i after its delay, or is lost. The
///   UAV applies the newest command it has received and keeps it until a newer one arrives;
///   before the first one arrives it applies zero acceleration (it starts at rest).
/// - Delays are in whole steps, the update or command being used from the first control step
///   at or after its arrival: k = ceil(delay / dt), so 50 ms acts as 100 ms at dt = 0.1 s.
///   delay = latency + jitter (2u - 1), u uniform in [0, 1), clipped at 0 (uniform in
///   [latency - jitter, latency + jitter]); lost with probability `loss`. A delay that ends
///   after the horizon never arrives.
/// - Draws: per step, per UAV, always two uniforms (loss, then jitter), from a generator of
///   the episode seed with a purpose of its own, one for updates and one for commands. So the
///   draws of step t are the same whoever flies the episode: runs stay paired across
///   controllers, and the mission and NCE streams are untouched.
/// - An ideal link (all fields 0) stores and draws nothing; everything is bit-identical to
///   flying without it.

#include "base/rng.h"
#include "core/scenario.h"

#include <cstdint>
#include <limits>
#include <vector>

namespace vp::core {

struct EpisodeState;

/// Where a controller runs, which decides what the edge link does to it.
enum class Placement : std::uint8_t {
  kOnboard,  ///< on every UAV: its own state fresh, the other entities as last heard
  kEdge,     ///< on the vertiport edge server: the state as it is; commands cross the link
};
const char* ToString(Placement placement);

/// One UAV or NCE as an update carried it.
struct HeardEntity {
  Vec3 p = Vec3::Zero();  ///< m
  Vec3 v = Vec3::Zero();  ///< m/s
  bool present = false;   ///< UAVs: still flying at the update's step (NCEs: always)
};

/// Whole control steps before an update or command with a one-way delay of `delay_ms` can be
/// used: ceil(delay_ms / (1000 dt_s)), with 1e-9 of slack against rounding (100 ms at 0.1 s is
/// one step).
int LinkDelaySteps(double delay_ms, double dt_s);

class EdgeLink {
 public:
  /// False for an ideal link: nothing is stored, delayed, lost or drawn.
  bool enabled() const { return enabled_; }

  /// Start of an episode (`state` just reset, t = 0): seeds the generators from the episode's
  /// seed and index; every UAV holds the initial state.
  void Reset(const Model& model, const EpisodeState& state);
  /// After a step: the edge's picture at `state.t` goes out to every UAV (one draw pair per
  /// UAV), and each UAV takes the newest update that has arrived by `state.t`.
  void Broadcast(const EpisodeState& state);

  /// Step of the newest update UAV `receiver` holds.
  int heard_step(int receiver) const { return held_step_[receiver]; }
  /// UAV `uav` / NCE `nce` as UAV `receiver` last heard of it.
  const HeardEntity& heard_uav(int receiver, int uav) const {
    return held_[receiver * width_ + uav];
  }
  const HeardEntity& heard_nce(int receiver, int nce) const {
    return held_[receiver * width_ + num_uavs_ + nce];
  }

  /// An edge controller's commands `sent` at step `state.t` (one per UAV) go out; `delivered`
  /// gets what every UAV applies this step: its newest received command (zero before the
  /// first). Call once per step, before core::Step. With an ideal link `delivered` = `sent`.
  void DeliverCommands(const EpisodeState& state, const std::vector<Vec3>& sent,
                       std::vector<Vec3>* delivered);
  /// Step at which the command UAV `uav` applies was sent (-1: none yet).
  int command_step(int uav) const { return command_held_step_[uav]; }

 private:
  static constexpr int kNever = std::numeric_limits<int>::max();
  /// The step at which something sent at `sent_step` arrives (kNever if lost): two draws.
  int DrawArrival(Rng* rng, int sent_step) const;

  bool enabled_ = false;
  LinkConfig config_;
  double dt_ = 0.1;
  int horizon_ = 0;
  int num_uavs_ = 0, num_nces_ = 0, width_ = 0;  // width: UAVs then NCEs per update
  int ring_ = 1;  // updates / commands in flight are kept for this many steps

  Rng update_rng_, command_rng_;
  // Updates: the last ring_ pictures (ring_ x width_), their steps, and per picture and UAV
  // its arrival step; per UAV the picture it holds (num_uavs_ x width_) and its step.
  std::vector<HeardEntity> sent_;
  std::vector<int> sent_step_;
  std::vector<int> update_arrival_;
  std::vector<HeardEntity> held_;
  std::vector<int> held_step_;
  // Commands: the last ring_ command sets (ring_ x num_uavs_), their steps and arrival steps, and per
  // UAV the command it applies and the step it was sent.
  std::vector<Vec3> command_sent_;
  std::vector<int> command_sent_step_;
  std::vector<int> command_arrival_;
  std::vector<Vec3> command_held_;
  std::vector<int> command_held_step_;
};

}  // namespace vp::core
