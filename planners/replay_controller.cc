#include "planners/replay_controller.h"

#include "base/config_reader.h"

#include <nlohmann/json.hpp>

#include <cerrno>
#include <cstdlib>
#include <fstream>
#include <sstream>

namespace vp::planners {
namespace {

// strtod, not iostream >>: libstdc++'s operator>> does not read hexadecimal floats.
bool ParseDouble(const std::string& token, double* out) {
  char* end = nullptr;
  errno = 0;
  *out = std::strtod(token.c_str(), &end);
  return end != token.c_str() && *end == '\0' && errno != ERANGE;
}

}  // namespace

ReplayController::ReplayController(const std::string& path, int num_uavs) : path_(path) {
  std::ifstream in(path);
  if (!in) throw io::ConfigError(path + ": cannot be read");
  std::string line;
  auto fail = [&](int line_no, const std::string& what) {
    throw io::ConfigError(path + ": line " + std::to_string(line_no) + ": " + what);
  };
  if (!std::getline(in, line)) fail(1, "empty file");
  {
    std::istringstream head(line);
    std::string magic;
    int version = 0, n = -1;
    head >> magic >> version >> n;
    if (magic != "vertiport-replay" || version != 1) fail(1, "expected 'vertiport-replay 1 <num_uavs>'");
    if (n != num_uavs) {
      fail(1, "written for " + std::to_string(n) + " UAVs, the scenario has " + std::to_string(num_uavs));
    }
  }
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::istringstream fields(line);
    std::int64_t episode = -1;
    int t = -1;
    if (!(fields >> episode >> t) || episode < 0 || t < 0) fail(line_no, "expected '<episode> <t>' first");
    std::vector<core::Vec3> actions(num_uavs);
    std::string token;
    for (int i = 0; i < 3 * num_uavs; ++i) {
      double value = 0.0;
      if (!(fields >> token) || !ParseDouble(token, &value)) {
        fail(line_no, "expected " + std::to_string(3 * num_uavs) + " numbers after episode and t");
      }
      actions[i / 3][i % 3] = value;
    }
    if (fields >> token) fail(line_no, "more than " + std::to_string(3 * num_uavs) + " numbers");
    if (!steps_.emplace(std::make_pair(episode, t), std::move(actions)).second) {
      fail(line_no, "episode " + std::to_string(episode) + " step " + std::to_string(t) + " given twice");
    }
  }
}

void ReplayController::Act(const core::Model& model, const core::EpisodeState& state,
                           const core::Observation* observation, std::vector<core::Vec3>* actions) {
  const auto it = steps_.find({state.episode, state.t});
  if (it == steps_.end()) {
    throw io::ConfigError(path_ + ": no actions for episode " + std::to_string(state.episode) +
                          " step " + std::to_string(state.t));
  }
  *actions = it->second;
  ++replayed_;
}

void ReplayController::WriteStats(nlohmann::json* stats) const {
  (*stats)["replayed_steps"] = replayed_;
}

}  // namespace vp::planners
