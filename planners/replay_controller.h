#pragma once
/// `replay:<file>`: commands read from a file, so that actions chosen elsewhere (a Python
/// policy, random actions) fly the C++ `run` exactly as they were given.
///
/// File format (text): a first line `vertiport-replay 1 <num_uavs>`, then one line per step
/// `<episode> <t> ax_0 ay_0 az_0 ... ax_{n-1} ay_{n-1} az_{n-1}`, m/s^2, each number in any
/// form strtod reads (C99 hexadecimal floats, e.g. Python's float.hex(), are exact).

#include "core/controller.h"

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace vp::planners {

class ReplayController : public core::Controller {
 public:
  /// Reads the whole file; throws io::ConfigError naming the file and line if it is malformed
  /// or written for another number of UAVs than `num_uavs`.
  ReplayController(const std::string& path, int num_uavs);

  std::string name() const override { return "replay:" + path_; }
  /// The actions were chosen by a policy that flew the environment (the Python module's
  /// policies are onboard): they apply as given.
  core::Placement placement() const override { return core::Placement::kOnboard; }
  /// Throws io::ConfigError if the file has no line for (state.episode, state.t): a replay
  /// that runs past its data is a wrong input, not something to hover through.
  void Act(const core::Model& model, const core::EpisodeState& state,
           const core::Observation* observation, std::vector<core::Vec3>* actions) override;
  void WriteStats(nlohmann::json* stats) const override;

 private:
  std::string path_;
  std::map<std::pair<std::int64_t, int>, std::vector<core::Vec3>> steps_;
  std::int64_t replayed_ = 0;
};

}  // namespace vp::planners
