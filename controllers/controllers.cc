#include "controllers/controllers.h"

#include "planners/controller_factory.h"
#ifdef VP_WITH_LEARNING
#include "learning/learned_controller.h"
#endif

namespace vp::controllers {

const core::ControllerRegistry& Registry() {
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

bool WithLearning() {
#ifdef VP_WITH_LEARNING
  return true;
#else
  return false;
#endif
}

}  // namespace vp::controllers
