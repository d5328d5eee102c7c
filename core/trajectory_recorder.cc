#include "core/trajectory_recorder.h"

#include "base/atomic_file.h"
#include "core/run_directory.h"

#include <nlohmann/json.hpp>

namespace vp::core {

struct TrajectoryRecorder::Open {
  std::unique_ptr<io::AtomicFile> file;
};

namespace {
nlohmann::json Vec(const Vec3& v) { return {v.x(), v.y(), v.z()}; }

nlohmann::json StateRecord(const EpisodeState& s, const std::vector<Vec3>* commanded,
                           const StepResult* result, const Controller* controller) {
  nlohmann::json uavs = nlohmann::json::array();
  for (int i = 0; i < static_cast<int>(s.uavs.size()); ++i) {
    const UavState& u = s.uavs[i];
    const bool acting = result && result->was_active[i];
    nlohmann::json record = {{"id", i},
                             {"p", Vec(u.p)},
                             {"v", Vec(u.v)},
                             {"a_cmd", acting ? Vec((*commanded)[i]) : Vec(Vec3::Zero())},
                             {"a", acting ? Vec(result->applied[i]) : Vec(Vec3::Zero())},
                             {"status", ToString(u.status)}};
    if (acting && controller) controller->DescribeLastStep(i, &record);
    uavs.push_back(std::move(record));
  }
  nlohmann::json nces = nlohmann::json::array();
  for (int k = 0; k < static_cast<int>(s.nces.size()); ++k) {
    nces.push_back({{"id", k}, {"p", Vec(s.nces[k].p)}, {"v", Vec(s.nces[k].v)}});
  }
  nlohmann::json events = nlohmann::json::array();
  if (result) {
    for (const StepEvent& e : result->events) {
      nlohmann::json ev = {{"type", ToString(e.type)}, {"uav", e.uav}};
      if (e.type == EventType::kCollision) {
        ev["with"] = std::string(ToString(e.with_kind)) + ":" + std::to_string(e.with);
      } else {
        ev["with"] = nullptr;
      }
      events.push_back(ev);
    }
  }
  return {{"t", s.t}, {"uavs", uavs}, {"nces", nces}, {"events", events}};
}
}  // namespace

TrajectoryRecorder::TrajectoryRecorder(std::string dir, std::string scenario_name,
                                       std::string controller_name)
    : dir_(std::move(dir)), scenario_(std::move(scenario_name)),
      controller_(std::move(controller_name)) {}

TrajectoryRecorder::~TrajectoryRecorder() = default;

std::string TrajectoryRecorder::EpisodeFileName(std::int64_t episode) { return TrajectoryFileName(episode); }

void TrajectoryRecorder::BeginEpisode(const Model& model, const EpisodeState& state) {
  open_ = std::make_unique<Open>();
  open_->file = std::make_unique<io::AtomicFile>(dir_ + "/" + EpisodeFileName(state.episode));
  const ScenarioConfig& c = model.config();
  nlohmann::json components = nlohmann::json::array();
  for (const auto& comp : model.structure().components()) {
    // The observation's description of the solid (length = 2 half lengths, exact in doubles).
    const geometry::ShapeFeatures s = geometry::FeaturesOf(comp.shape);
    components.push_back({{"name", comp.name},
                          {"kind", geometry::ToString(comp.kind)},
                          {"center", Vec(s.center)},
                          {"axis", Vec(s.axis)},
                          {"radius", s.radius},
                          {"length", 2.0 * s.half_length}});
  }
  nlohmann::json missions = nlohmann::json::array();
  for (int i = 0; i < static_cast<int>(state.uavs.size()); ++i) {
    const Mission& m = state.uavs[i].mission;
    missions.push_back({{"uav", i},
                        {"type", ToString(m.type)},
                        {"start", Vec(m.start)},
                        {"destination", Vec(m.destination)},
                        {"pad", model.structure().components()[model.structure().pads()[m.pad].component].name}});
  }
  const nlohmann::json header = {
      {"header", true},           {"scenario", scenario_},        {"controller", controller_},
      {"seed", state.seed},       {"episode", state.episode},     {"dt", c.dt},
      {"uav_radius", c.uav_radius}, {"nce_radius", c.nce_radius}, {"delta", c.delta},
      {"airspace", {{"lo", Vec(c.airspace_lo)}, {"hi", Vec(c.airspace_hi)}}},
      {"components", components}, {"missions", missions}};
  open_->file->stream() << header.dump() << '\n';
}

void TrajectoryRecorder::OnStep(const Model& model, const EpisodeState& before,
                                const std::vector<Vec3>& actions, const StepResult& result,
                                const EpisodeState& after) {
  open_->file->stream() << StateRecord(before, &actions, &result, controller_object_).dump() << '\n';
}

void TrajectoryRecorder::EndEpisode(const Model& model, const EpisodeState& state) {
  open_->file->stream() << StateRecord(state, nullptr, nullptr, nullptr).dump() << '\n';
  open_->file->Commit();
  open_.reset();
}

}  // namespace vp::core
