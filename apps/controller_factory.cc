#include "apps/controller_factory.h"

#include "core/base/config_reader.h"
#include "planners/controller_factory.h"
#ifdef VP_WITH_LEARNING
#include "learning/learned_controller.h"
#endif

namespace vp::apps {

std::unique_ptr<core::Controller> MakeController(const std::string& name, const core::Model& model) {
  if (auto c = planners::MakeClassicalController(name, model)) return c;
#ifdef VP_WITH_LEARNING
  if (auto c = learning::MakeLearnedController(name)) return c;
#endif
  throw io::ConfigError("--controller: unknown controller '" + name +
                        "' (known: straight, potential, ompl:<RRT|SST|KPIECE1|EST|PDST>, "
                        "dream:<policy file>, nno:<policy file>)");
}

}  // namespace vp::apps
