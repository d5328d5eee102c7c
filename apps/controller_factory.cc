#include "apps/controller_factory.h"

#include "controllers/controllers.h"
#include "safety/safety_spec.h"

namespace vp::apps {

const core::ControllerRegistry& Controllers() { return controllers::Registry(); }

std::unique_ptr<core::Controller> MakeController(const std::string& name, const core::Model& model) {
  return Controllers().Make(name, model);
}

void AddSafetyOptions(CLI::App* app, SafetyOptions* options, const std::string& flag) {
  app->add_option(flag, options->layer, safety::SafetyParamsHelp())->capture_default_str();
}

std::unique_ptr<core::Controller> ApplySafety(std::unique_ptr<core::Controller> controller,
                                              const SafetyOptions& options) {
  return safety::WithSafety(std::move(controller), options.layer);
}

}  // namespace vp::apps
