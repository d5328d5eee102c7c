#include "planners/controller_factory.h"

#include "planners/ompl_config.h"
#include "planners/ompl_controller.h"
#include "planners/reactive.h"
#include "planners/replay_controller.h"

namespace vp::planners {

std::unique_ptr<core::Controller> MakeClassicalController(const std::string& name,
                                                          const core::Model& model) {
  if (name == "straight") return std::make_unique<StraightController>();
  if (name == "potential") return std::make_unique<PotentialController>();
  // Throws io::ConfigError listing the valid planners for an unknown one.
  if (name.rfind("ompl:", 0) == 0) {
    return std::make_unique<OmplController>(model, name, ParseOmplControllerName(name));
  }
  if (name.rfind("replay:", 0) == 0) {
    return std::make_unique<ReplayController>(name.substr(7), model.config().num_uavs);
  }
  return nullptr;
}

}  // namespace vp::planners
