#pragma once
/// Trajectory JSONL files (SPEC section 7), one per episode: a header record (scenario,
/// structure components, missions), then one record per step t with the state at time t, the
/// commanded acceleration and the acceleration applied from t to t + 1, and the events that
/// step produced; a last record holds the final state (no actions, no events).
/// Each file is written to a temporary and renamed when the episode ends.
/// With set_controller(), each active UAV's step record also carries what the controller adds
/// through Controller::DescribeLastStep() (e.g. the safety layer's "safety" object).

#include "core/controller.h"
#include "core/runner.h"

#include <memory>
#include <string>

namespace vp::core {

class TrajectoryRecorder : public StepObserver {
 public:
  /// Files go to `dir/episode_NNNN.jsonl`; `dir` must exist.
  TrajectoryRecorder(std::string dir, std::string scenario_name, std::string controller_name);
  ~TrajectoryRecorder() override;

  void BeginEpisode(const Model& model, const EpisodeState& state) override;
  void OnStep(const Model& model, const EpisodeState& before, const std::vector<Vec3>& actions,
              const StepResult& result, const EpisodeState& after) override;
  void EndEpisode(const Model& model, const EpisodeState& state) override;

  /// The controller whose Act() produced the recorded commands (not owned, may be null): its
  /// DescribeLastStep() annotates each active UAV's step record.
  void set_controller(const Controller* controller) { controller_object_ = controller; }

  /// The file name of an episode (core/run_directory.h, TrajectoryFileName).
  static std::string EpisodeFileName(std::int64_t episode);

 private:
  struct Open;
  std::string dir_, scenario_, controller_;
  const Controller* controller_object_ = nullptr;
  std::unique_ptr<Open> open_;
};

}  // namespace vp::core
