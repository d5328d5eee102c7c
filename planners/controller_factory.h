#pragma once
/// Classical controllers by command-line name.

#include "core/controller.h"
#include "core/controller_registry.h"

#include <memory>
#include <string>

namespace vp::planners {

/// Adds "straight", "potential", "orca[,key=value...]" and "ompl:<PLANNER>[,key=value...]"
/// (and "replay:<file>") to `registry`.
void AddClassicalControllers(core::ControllerRegistry* registry);

/// The classical controller `name`, or null if the name is not a classical controller.
std::unique_ptr<core::Controller> MakeClassicalController(const std::string& name,
                                                          const core::Model& model);

}  // namespace vp::planners
