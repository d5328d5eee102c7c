#include "planners/controller_factory.h"

#include "planners/reactive.h"

namespace vp::planners {

std::unique_ptr<core::Controller> MakeClassicalController(const std::string& name,
                                                          const core::Model& model) {
  if (name == "straight") return std::make_unique<StraightController>();
  if (name == "potential") return std::make_unique<PotentialController>();
  return nullptr;
}

}  // namespace vp::planners
