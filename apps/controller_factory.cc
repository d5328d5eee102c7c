#include "apps/controller_factory.h"

#include "core/io/config_reader.h"
#include "planners/controller_factory.h"

namespace vp::apps {

std::unique_ptr<core::Controller> MakeController(const std::string& name, const core::Model& model) {
  if (auto c = planners::MakeClassicalController(name, model)) return c;
  throw io::ConfigError("--controller: unknown controller '" + name +
                        "' (known: straight, potential)");
}

}  // namespace vp::apps
