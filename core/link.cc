#include "core/link.h"

#include "core/state.h"

#include <algorithm>
#include <cmath>

namespace vp::core {
namespace {

// Purposes of the link's generators in DeriveSeed(seed, episode, purpose): distinct from the
// simulator's mission (0) and NCE (1) streams, so a link never changes missions or NCE paths.
constexpr std::uint64_t kLinkUpdatePurpose = 0x4C494E4B5550ULL;   // "LINKUP"
constexpr std::uint64_t kLinkCommandPurpose = 0x4C494E4B434DULL;  // "LINKCM"

}  // namespace

const char* ToString(Placement placement) {
  return placement == Placement::kOnboard ? "onboard" : "edge";
}

int LinkDelaySteps(double delay_ms, double dt_s) {
  const double steps = delay_ms / (1000.0 * dt_s);
  if (!(steps > 1e-9)) return 0;
  const double k = std::ceil(steps - 1e-9);
  return k >= double(std::numeric_limits<int>::max() / 2) ? std::numeric_limits<int>::max() / 2
                                                          : static_cast<int>(k);
}

int EdgeLink::DrawArrival(Rng* rng, int sent_step) const {
  // Both draws always happen, so the stream advances the same whatever is lost or delayed.
  const double u_loss = rng->Uniform();
  const double u_jitter = rng->Uniform();
  if (u_loss < config_.loss) return kNever;
  const double delay_ms =
      std::max(0.0, config_.latency_ms + config_.jitter_ms * (2.0 * u_jitter - 1.0));
  const int k = LinkDelaySteps(delay_ms, dt_);
  if (k > horizon_) return kNever;  // would arrive after the episode
  return sent_step + k;
}

void EdgeLink::Reset(const Model& model, const EpisodeState& state) {
  const ScenarioConfig& c = model.config();
  config_ = c.link;
  enabled_ = config_.latency_ms != 0.0 || config_.jitter_ms != 0.0 || config_.loss != 0.0;
  if (!enabled_) return;
  dt_ = c.dt;
  horizon_ = c.horizon_steps;
  num_uavs_ = static_cast<int>(state.uavs.size());
  num_nces_ = static_cast<int>(state.nces.size());
  width_ = num_uavs_ + num_nces_;
  // Anything sent more than the longest delay ago has arrived or never will.
  ring_ = std::min(LinkDelaySteps(config_.latency_ms + config_.jitter_ms, dt_), horizon_) + 1;

  update_rng_.Seed(DeriveSeed(state.seed, static_cast<std::uint64_t>(state.episode), kLinkUpdatePurpose));
  command_rng_.Seed(DeriveSeed(state.seed, static_cast<std::uint64_t>(state.episode), kLinkCommandPurpose));

  sent_.assign(static_cast<std::size_t>(ring_) * width_, HeardEntity{});
  sent_step_.assign(ring_, -1);
  update_arrival_.assign(static_cast<std::size_t>(ring_) * num_uavs_, kNever);
  held_.assign(static_cast<std::size_t>(num_uavs_) * width_, HeardEntity{});
  held_step_.assign(num_uavs_, 0);
  command_sent_.assign(static_cast<std::size_t>(ring_) * num_uavs_, Vec3::Zero());
  command_sent_step_.assign(ring_, -1);
  command_arrival_.assign(static_cast<std::size_t>(ring_) * num_uavs_, kNever);
  command_held_.assign(num_uavs_, Vec3::Zero());
  command_held_step_.assign(num_uavs_, -1);

  // The initial state is known to every UAV (missions and starts are set before take-off).
  HeardEntity* picture = sent_.data();
  for (int j = 0; j < num_uavs_; ++j) picture[j] = {state.uavs[j].p, state.uavs[j].v, state.uavs[j].active()};
  for (int k = 0; k < num_nces_; ++k) picture[num_uavs_ + k] = {state.nces[k].p, state.nces[k].v, true};
  sent_step_[0] = state.t;
  for (int i = 0; i < num_uavs_; ++i) {
    update_arrival_[i] = state.t;
    std::copy(picture, picture + width_, held_.begin() + static_cast<std::ptrdiff_t>(i) * width_);
    held_step_[i] = state.t;
  }
}

void EdgeLink::Broadcast(const EpisodeState& state) {
  if (!enabled_) return;
  const int s = state.t;
  const int slot = s % ring_;
  HeardEntity* picture = sent_.data() + static_cast<std::ptrdiff_t>(slot) * width_;
  for (int j = 0; j < num_uavs_; ++j) picture[j] = {state.uavs[j].p, state.uavs[j].v, state.uavs[j].active()};
  for (int k = 0; k < num_nces_; ++k) picture[num_uavs_ + k] = {state.nces[k].p, state.nces[k].v, true};
  sent_step_[slot] = s;
  for (int i = 0; i < num_uavs_; ++i) update_arrival_[slot * num_uavs_ + i] = DrawArrival(&update_rng_, s);

  // Each UAV takes the newest picture that has arrived (newer than the one it holds).
  for (int i = 0; i < num_uavs_; ++i) {
    const int oldest = std::max(held_step_[i] + 1, s - ring_ + 1);
    for (int q = s; q >= oldest; --q) {
      const int qs = q % ring_;
      if (sent_step_[qs] != q || update_arrival_[qs * num_uavs_ + i] > s) continue;
      const HeardEntity* from = sent_.data() + static_cast<std::ptrdiff_t>(qs) * width_;
      std::copy(from, from + width_, held_.begin() + static_cast<std::ptrdiff_t>(i) * width_);
      held_step_[i] = q;
      break;
    }
  }
}

void EdgeLink::DeliverCommands(const EpisodeState& state, const std::vector<Vec3>& sent,
                               std::vector<Vec3>* delivered) {
  if (!enabled_) {
    *delivered = sent;
    return;
  }
  const int t = state.t;
  const int slot = t % ring_;
  command_sent_step_[slot] = t;
  for (int i = 0; i < num_uavs_; ++i) {
    command_sent_[slot * num_uavs_ + i] = sent[i];
    command_arrival_[slot * num_uavs_ + i] = DrawArrival(&command_rng_, t);
  }
  delivered->resize(num_uavs_);
  for (int i = 0; i < num_uavs_; ++i) {
    const int oldest = std::max(command_held_step_[i] + 1, t - ring_ + 1);
    for (int q = t; q >= oldest; --q) {
      const int qs = q % ring_;
      if (command_sent_step_[qs] != q || command_arrival_[qs * num_uavs_ + i] > t) continue;
      command_held_[i] = command_sent_[qs * num_uavs_ + i];
      command_held_step_[i] = q;
      break;
    }
    (*delivered)[i] = command_held_[i];
  }
}

}  // namespace vp::core
