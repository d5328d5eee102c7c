#pragma once
/// Classical controllers by command-line name.

#include "core/controller.h"

#include <memory>
#include <string>

namespace vp::planners {

/// "straight", "potential" (and, with the OMPL issue, "ompl:<PLANNER>"); null if the name is
/// not a classical controller.
std::unique_ptr<core::Controller> MakeClassicalController(const std::string& name,
                                                          const core::Model& model);

}  // namespace vp::planners
