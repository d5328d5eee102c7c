#include "apps/controller_factory.h"

#include <optional>

#include "planners/controller_factory.h"
#include "safety/safety_layer.h"
#include "safety/safety_spec.h"
#ifdef VP_WITH_LEARNING
#include "learning/learned_controller.h"
#endif

namespace vp::apps {

const core::ControllerRegistry& Controllers() {
  static const core::ControllerRegistry registry = [] {
    core::ControllerRegistry r;
    planners::AddClassicalControllers(&r);
#ifdef VP_WITH_LEARNING
    learning::AddLearnedControllers(&r);
#endif
    return r;
  }();
  return registry;
}

std::unique_ptr<core::Controller> MakeController(const std::string& name, const core::Model& model) {
  return Controllers().Make(name, model);
}

void AddSafetyOptions(CLI::App* app, SafetyOptions* options, const std::string& flag) {
  app->add_option(flag, options->layer, safety::SafetyParamsHelp())->capture_default_str();
}

std::unique_ptr<core::Controller> ApplySafety(std::unique_ptr<core::Controller> controller,
                                              const SafetyOptions& options) {
  const std::optional<safety::SafetyConfig> config = safety::ParseSafetySpec(options.layer);
  if (!config) return controller;
  return std::make_unique<safety::SafetyLayer>(std::move(controller), *config);
}

}  // namespace vp::apps
