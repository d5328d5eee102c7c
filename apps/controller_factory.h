#pragma once
/// Every controller of the testbed by command-line name (SPEC section 7): classical ones from
/// planners/, learned ones from learning/ (when built).

#include "core/controller.h"

#include <memory>
#include <string>

namespace vp::apps {

/// Throws io::ConfigError listing the known names if `name` is not one.
std::unique_ptr<core::Controller> MakeController(const std::string& name, const core::Model& model);

}  // namespace vp::apps
