#include "planners/controller_factory.h"

#include "planners/ompl_config.h"
#include "planners/ompl_controller.h"
#include "planners/orca.h"
#include "planners/reactive.h"
#include "planners/replay_controller.h"

namespace vp::planners {

void AddClassicalControllers(core::ControllerRegistry* registry) {
  registry->Add({"straight", "straight", "straight line to the destination, no avoidance",
                 [](const std::string&, const core::Model&) -> std::unique_ptr<core::Controller> {
                   return std::make_unique<StraightController>();
                 }});
  registry->Add({"potential", "potential",
                 "potential field with a side approach to the lower pads (the DAgger expert)",
                 [](const std::string&, const core::Model&) -> std::unique_ptr<core::Controller> {
                   return std::make_unique<PotentialController>();
                 }});
  registry->Add({"orca,", "orca[,key=value...]",
                 "3-D optimal reciprocal collision avoidance (ORCA) over the 3 m sensing range; "
                 ",key=value suffixes set OrcaConfig fields (e.g. orca,time_horizon=3)",
                 [](const std::string& name, const core::Model&) -> std::unique_ptr<core::Controller> {
                   return std::make_unique<OrcaController>(ParseOrcaControllerName(name), name);
                 }});
  // ParseOmplControllerName throws io::ConfigError listing the valid planners for an unknown one.
  std::string planners;
  for (const std::string& p : KnownOmplPlanners()) planners += (planners.empty() ? "" : "|") + p;
  registry->Add({"ompl:", "ompl:<" + planners + ">",
                 "OMPL kinodynamic planner; ,key=value suffixes set OmplConfig fields "
                 "(e.g. ompl:SST,max_iterations=3000)",
                 [](const std::string& name, const core::Model& model) -> std::unique_ptr<core::Controller> {
                   return std::make_unique<OmplController>(model, name, ParseOmplControllerName(name));
                 }});
  registry->Add({"replay:", "replay:<actions file>",
                 "replays actions chosen elsewhere (hexadecimal floats, planners/replay_controller.h)",
                 [](const std::string& name, const core::Model& model) -> std::unique_ptr<core::Controller> {
                   return std::make_unique<ReplayController>(name.substr(7), model.config().num_uavs);
                 }});
}

std::unique_ptr<core::Controller> MakeClassicalController(const std::string& name,
                                                          const core::Model& model) {
  core::ControllerRegistry registry;
  AddClassicalControllers(&registry);
  const core::ControllerSpec* spec = registry.Find(name);
  return spec ? spec->make(name, model) : nullptr;
}

}  // namespace vp::planners
