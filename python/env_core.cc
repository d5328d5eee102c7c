#include "python/env_core.h"

#include "base/config_reader.h"
#include "controllers/controllers.h"
#include "core/run_directory.h"
#include "safety/safety_layer.h"
#include "safety/safety_spec.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <sstream>
#include <stdexcept>

namespace vp::python {
namespace {

std::string Str(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

}  // namespace

// The scenario's flat numeric fields and their bounds are declared once, in core/scenario.cc.
const std::vector<std::string>& OverrideNames() { return core::ScenarioOverrideNames(); }

void ApplyOverride(core::ScenarioConfig* config, const std::string& key, double value) {
  core::SetScenarioField(config, key, value, "override '" + key + "'");
}

ObservationLayout MakeLayout(const core::Model& model, int max_entities) {
  const core::ScenarioConfig& c = model.config();
  const int all = (c.num_uavs - 1) + c.num_nces + model.num_components();
  ObservationLayout l;
  l.max_entities = max_entities < 0 ? all : std::min(max_entities, all);
  l.ego_offset = 0;
  l.entities_offset = core::kEgoFeatures;
  l.mask_offset = l.entities_offset + l.max_entities * core::kEntityFeatures;
  l.size = l.mask_offset + l.max_entities;
  return l;
}

void WritePaddedObservation(const core::Model& model, const core::EpisodeState& state, int uav,
                            const ObservationLayout& layout, core::Observation* scratch, float* out) {
  scratch->Clear();
  core::AppendAgentObservation(model, state, uav, scratch);
  const int k = std::min(scratch->num_entities(0), layout.max_entities);
  const int pad = layout.max_entities - k;
  std::memcpy(out + layout.ego_offset, scratch->ego.data(), sizeof(float) * core::kEgoFeatures);
  float* rows = out + layout.entities_offset;
  std::memcpy(rows, scratch->entities.data(), sizeof(float) * k * core::kEntityFeatures);
  std::memset(rows + k * core::kEntityFeatures, 0, sizeof(float) * pad * core::kEntityFeatures);
  float* mask = out + layout.mask_offset;
  std::fill(mask, mask + k, 1.0f);
  std::fill(mask + k, mask + layout.max_entities, 0.0f);
}

EnvCore::EnvCore(ModelPtr model, int max_entities)
    : model_(std::move(model)), layout_(MakeLayout(*model_, max_entities)) {
  const int n = model_->config().num_uavs;
  actions_.assign(n, core::Vec3::Zero());
  given_.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    names_.emplace_back("uav_" + std::to_string(i));
    index_[names_.back()] = i;
  }
}

void EnvCore::Reset(std::uint64_t seed, std::int64_t episode) {
  if (episode < 0) throw std::invalid_argument("reset: episode " + std::to_string(episode) + " must be >= 0");
  core::ResetEpisode(*model_, seed, episode, &state_);
  ++generation_;
}

void EnvCore::Observe(int uav, float* out) const {
  WritePaddedObservation(*model_, state_, uav, layout_, &scratch_, out);
}

std::vector<int> EnvCore::ActiveUavs() const {
  std::vector<int> active;
  for (int i = 0; i < static_cast<int>(state_.uavs.size()); ++i) {
    if (state_.uavs[i].active()) active.push_back(i);
  }
  return active;
}

void EnvCore::RequireSteppable() const {
  if (!has_reset()) throw std::logic_error("step: call reset() first");
  if (state_.done) throw std::logic_error("step: the episode has ended (no active agents): call reset()");
}

void EnvCore::BeginStep() {
  RequireSteppable();
  for (core::Vec3& a : actions_) a.setZero();
  std::fill(given_.begin(), given_.end(), 0);
  num_given_ = 0;
}

int EnvCore::ActiveIndex(const std::string& name) const {
  const auto it = index_.find(name);
  if (it == index_.end() || !state_.uavs[it->second].active()) {
    throw std::invalid_argument("step: action for '" + name + "': not an active agent (active: " + ActiveList() + ")");
  }
  return it->second;
}

void EnvCore::SetAction(int uav, const core::Vec3& action) {
  CheckFinite(action, uav);
  actions_[uav] = action;
  given_[uav] = 1;
  ++num_given_;
}

std::vector<AgentStep> EnvCore::FinishStep() {
  const int n = num_uavs();
  if (num_given_ != state_.num_active) {
    for (int i = 0; i < n; ++i) {
      if (state_.uavs[i].active() && !given_[i]) {
        throw std::invalid_argument("step: no action for active agent '" + names_[i] + "'");
      }
    }
  }
  core::Step(*model_, actions_, &state_, &result_);

  std::vector<AgentStep> steps;
  std::vector<int> slot(n, -1);
  for (int i = 0; i < n; ++i) {
    if (!result_.was_active[i]) continue;
    const core::UavState& u = state_.uavs[i];
    AgentStep a;
    a.uav = i;
    a.reward = result_.rewards[i];
    a.terminated = u.status == core::UavStatus::kSuccess || u.status == core::UavStatus::kCollided;
    a.truncated = u.status == core::UavStatus::kTimeout;
    a.limit_exceeded = result_.limit_exceeded[i];
    if (!u.active()) {
      a.ended = true;
      a.outcome = core::ToString(u.status);
      if (u.status == core::UavStatus::kCollided) {
        a.collided = true;
        a.collision_with = core::ToString(u.collision);
        a.partner = u.partner;
      }
      if (u.status == core::UavStatus::kSuccess) {
        a.arrived = true;
        a.arrival_time_s = u.end_step * model_->config().dt;
      }
    }
    slot[i] = static_cast<int>(steps.size());
    steps.push_back(std::move(a));
  }
  for (const core::StepEvent& ev : result_.events) {
    if (ev.type == core::EventType::kBoundary) steps.at(slot.at(ev.uav)).boundary_exit = true;
  }
  return steps;
}

void EnvCore::StepRows(const double* rows) {
  RequireSteppable();
  for (int i = 0; i < num_uavs(); ++i) {
    actions_[i] = core::Vec3(rows[3 * i], rows[3 * i + 1], rows[3 * i + 2]);
    if (state_.uavs[i].active()) CheckFinite(actions_[i], i);
  }
  core::Step(*model_, actions_, &state_, &result_);
}

void EnvCore::CheckFinite(const core::Vec3& a, int uav) const {
  if (!std::isfinite(a.x()) || !std::isfinite(a.y()) || !std::isfinite(a.z())) {
    throw std::invalid_argument("step: action for '" + names_[uav] + "' is not finite: [" + Str(a.x()) + ", " +
                                Str(a.y()) + ", " + Str(a.z()) + "]");
  }
}

std::string EnvCore::ActiveList() const {
  std::string s;
  for (int i : ActiveUavs()) s += (s.empty() ? "" : ", ") + names_[i];
  return s.empty() ? "none" : s;
}

bool EpisodeTracker::NewEpisode(const EnvCore& e) {
  if (&e == env && e.generation() == generation) return false;
  env = &e;
  generation = e.generation();
  return true;
}

void RequireSameModel(const EnvCore& env, const EnvCore::ModelPtr& model, const char* who) {
  if (env.model_ptr() != model) {
    throw std::invalid_argument(std::string(who) +
                                ": made for another environment's scenario; create it with this env");
  }
  if (!env.has_reset()) throw std::logic_error(std::string(who) + ": call env.reset() first");
}

// The binary's registry and safety decorator (controllers/controllers.h, safety::WithSafety).
ControllerCore::ControllerCore(const std::string& name, const EnvCore& env, const std::string& safety)
    : model_(env.model_ptr()),
      controller_(safety::WithSafety(controllers::Registry().Make(name, *model_), safety)) {
  actions_.assign(model_->config().num_uavs, core::Vec3::Zero());
}

ControllerCore::~ControllerCore() = default;

const std::vector<core::Vec3>& ControllerCore::Act(const EnvCore& env) {
  RequireSameModel(env, model_, "controller.act");
  if (tracker_.NewEpisode(env)) controller_->BeginEpisode(*model_, env.state());
  for (core::Vec3& a : actions_) a.setZero();
  controller_->Act(*model_, env.state(), nullptr, &actions_);
  return actions_;
}

void ControllerCore::EndEpisode(const EnvCore& env) {
  RequireSameModel(env, model_, "controller.end_episode");
  controller_->EndEpisode(*model_, env.state());
}

std::string ControllerCore::StatsJson() const {
  nlohmann::json j = nlohmann::json::object();
  controller_->WriteStats(&j);
  return j.dump();
}

std::string ControllerCore::name() const { return controller_->name(); }

std::string ControllerCore::placement() const { return core::ToString(controller_->placement()); }

namespace {
// The layer needs an inner controller; this one is never asked to act.
class Proposed : public core::Controller {
 public:
  std::string name() const override { return "python"; }
  // A Python policy flies the environment's observations: onboard.
  core::Placement placement() const override { return core::Placement::kOnboard; }
  void Act(const core::Model&, const core::EpisodeState&, const core::Observation*,
           std::vector<core::Vec3>*) override {}
};
}  // namespace

SafetyFilterCore::SafetyFilterCore(const EnvCore& env, const std::string& safety) : model_(env.model_ptr()) {
  const auto config = safety::ParseSafetySpec(safety);
  if (!config) throw io::ConfigError("SafetyFilter: safety 'none' filters nothing");
  layer_ = std::make_unique<safety::SafetyLayer>(std::make_unique<Proposed>(), *config);
}

SafetyFilterCore::~SafetyFilterCore() = default;

void SafetyFilterCore::RequireEnv(const EnvCore& env) const { RequireSameModel(env, model_, "SafetyFilter.filter"); }

int SafetyFilterCore::num_uavs() const { return model_->config().num_uavs; }

void SafetyFilterCore::Filter(const EnvCore& env, const double* proposed, double* safe, bool* modified) {
  RequireEnv(env);
  if (tracker_.NewEpisode(env)) layer_->BeginEpisode(*model_, env.state());
  for (int i = 0; i < num_uavs(); ++i) {
    const core::Vec3 nominal(proposed[3 * i], proposed[3 * i + 1], proposed[3 * i + 2]);
    core::Vec3 applied = nominal;
    if (env.state().uavs[i].active()) applied = layer_->Project(*model_, env.state(), i, nominal).action;
    for (int k = 0; k < 3; ++k) safe[3 * i + k] = applied[k];
    modified[i] = !(applied == nominal);
  }
}

std::string SafetyFilterCore::StatsJson() const {
  nlohmann::json j = nlohmann::json::object();
  layer_->stats().WriteJson(&j);
  return j.dump();
}

void RunAccumulatorCore::AddEpisode(const EnvCore& env) {
  const core::EpisodeState& s = env.state();
  if (!s.done) throw std::logic_error("RunAccumulator.add_episode: the episode has not ended");
  core::AppendMissionRecords(env.model(), s, &run_.missions);
  double total = 0.0;
  for (const core::UavState& u : s.uavs) total += u.episode_reward;
  run_.episode_rewards.push_back(total);
  run_.env_steps += s.t;
  run_.non_finite_actions += s.non_finite_actions;
  model_ = env.model_ptr();
}

std::string RunAccumulatorCore::SummaryJson() const {
  nlohmann::json j;
  core::WriteSummaryMetrics(run_, model_.get(), &j);
  return j.dump();
}

Batch::Batch(const core::Model& model, std::uint64_t seed, int num_envs,
             const ObservationLayout& layout, const BatchBuffers& buffers)
    : model_(&model), layout_(layout), buf_(buffers), num_envs_(num_envs) {
  Reset(seed);
}

void Batch::Reset(std::uint64_t seed) {
  env_ = std::make_unique<core::VectorEnv>(*model_, seed, num_envs_);
  const int u = model_->config().num_uavs;
  const std::size_t cells = static_cast<std::size_t>(num_envs_) * u;
  std::fill(buf_.rewards, buf_.rewards + cells, 0.0);
  std::fill(buf_.terminated, buf_.terminated + cells, 0);
  std::fill(buf_.truncated, buf_.truncated + cells, 0);
  std::fill(buf_.events, buf_.events + cells, 0);
  std::fill(buf_.collision_kind, buf_.collision_kind + cells, 0);
  std::fill(buf_.done, buf_.done + num_envs_, 0);
  WriteObservations();
}

void Batch::CheckActions() const {
  const int u = model_->config().num_uavs;
  for (int e = 0; e < num_envs_; ++e) {
    const core::EpisodeState& s = env_->state(e);
    for (int i = 0; i < u; ++i) {
      if (!s.uavs[i].active()) continue;
      const double* a = buf_.actions + (static_cast<std::size_t>(e) * u + i) * 3;
      if (!std::isfinite(a[0]) || !std::isfinite(a[1]) || !std::isfinite(a[2])) {
        throw std::invalid_argument("VectorEnv.step: action of env " + std::to_string(e) + " uav " +
                                    std::to_string(i) + " is not finite (" + Str(a[0]) + ", " +
                                    Str(a[1]) + ", " + Str(a[2]) + ")");
      }
    }
  }
}

int Batch::Step() {
  const int u = model_->config().num_uavs;
  auto& actions = env_->actions();
  for (int e = 0; e < num_envs_; ++e) {
    const double* a = buf_.actions + static_cast<std::size_t>(e) * u * 3;
    for (int i = 0; i < u; ++i) actions[e][i] = core::Vec3(a[3 * i], a[3 * i + 1], a[3 * i + 2]);
  }
  const int steps = env_->Step();
  for (int e = 0; e < num_envs_; ++e) {
    const core::StepResult& r = env_->result(e);
    const std::size_t row = static_cast<std::size_t>(e) * u;
    for (int i = 0; i < u; ++i) {
      buf_.rewards[row + i] = r.rewards[i];
      buf_.terminated[row + i] = 0;
      buf_.events[row + i] = 0;
      buf_.collision_kind[row + i] = 0;
      agent_steps_ += r.was_active[i];
    }
    for (const core::StepEvent& ev : r.events) {
      const std::size_t cell = row + ev.uav;
      if (ev.type == core::EventType::kSuccess) {
        buf_.events[cell] |= kEventSuccess;
        buf_.terminated[cell] = 1;
      } else if (ev.type == core::EventType::kCollision) {
        buf_.events[cell] |= kEventCollision;
        buf_.terminated[cell] = 1;
        buf_.collision_kind[cell] = static_cast<std::int8_t>(ev.with_kind);
      } else {
        buf_.events[cell] |= kEventBoundaryExit;
      }
    }
    // The state was already reset after a done, so timeouts follow from the result alone: at
    // the episode's end every UAV that was flying and did not terminate ran out of time.
    for (int i = 0; i < u; ++i) {
      buf_.truncated[row + i] = r.done && r.was_active[i] && !buf_.terminated[row + i];
    }
    buf_.done[e] = r.done;
  }
  WriteObservations();
  return steps;
}

void Batch::WriteObservations() {
  const int u = model_->config().num_uavs;
  for (int e = 0; e < num_envs_; ++e) {
    const core::EpisodeState& s = env_->state(e);
    buf_.episode[e] = s.episode;
    buf_.t[e] = s.t;
    for (int i = 0; i < u; ++i) {
      const std::size_t cell = static_cast<std::size_t>(e) * u + i;
      float* out = buf_.observations + cell * layout_.size;
      buf_.agent_mask[cell] = s.uavs[i].active();
      if (s.uavs[i].active()) {
        WritePaddedObservation(*model_, s, i, layout_, &scratch_, out);
      } else {
        std::memset(out, 0, sizeof(float) * layout_.size);
      }
    }
  }
}

}  // namespace vp::python
