#pragma once
/// Every controller of the testbed by command-line name (SPEC section 7), from the registry the
/// Python module uses too (controllers/controllers.h): classical ones from planners/, learned
/// ones from learning/ (when built). The safety layer is a decorator that every command applies
/// the same way (safety::WithSafety).

#include "core/controller.h"
#include "core/controller_registry.h"

#include <CLI/CLI.hpp>

#include <memory>
#include <string>

namespace vp::apps {

/// The registry of every controller family this binary has (controllers::Registry()).
const core::ControllerRegistry& Controllers();

/// Throws io::ConfigError listing the known names if `name` is not one.
std::unique_ptr<core::Controller> MakeController(const std::string& name, const core::Model& model);

/// The safety decorator's command-line setting.
struct SafetyOptions {
  /// "none" or a spec of safety/safety_spec.h: "ipopt[,key=value...]",
  /// "cbf[,key=value...]" or a YAML file.
  std::string layer = "none";
};

/// Adds `<flag>` (a safety spec; the help lists every parameter) to `app`.
void AddSafetyOptions(CLI::App* app, SafetyOptions* options, const std::string& flag = "--safety");

/// `controller` wrapped in the safety layer if `options` ask for one, else unchanged.
std::unique_ptr<core::Controller> ApplySafety(std::unique_ptr<core::Controller> controller,
                                              const SafetyOptions& options);

}  // namespace vp::apps
