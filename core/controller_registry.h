#pragma once
/// Every controller family by command-line name, in one table: name prefix -> factory, usage,
/// help. Modules add their families (planners::AddClassicalControllers,
/// learning::AddLearnedControllers) to the build's one registry, controllers::Registry()
/// (controllers/controllers.h); every command (run, demos, train --expert, report, bench, the
/// Python module) makes controllers through it, and help texts and the error for
/// an unknown name are generated from it. The safety layer is a decorator applied on top
/// (safety::WithSafety), so any command can offer it.

#include "core/controller.h"

#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace vp::core {

/// One family of controllers.
struct ControllerSpec {
  /// An exact name ("potential"); ending in ':', a prefix whose rest is the argument
  /// ("ompl:" + "SST,max_iterations=3000", "dream:" + policy file); ending in ',', a name that
  /// may be followed by options ("orca," matches "orca" and "orca,time_horizon=3").
  std::string prefix;
  std::string usage;  ///< as listed in help, e.g. "ompl:<RRT|SST|KPIECE1|EST|PDST>"
  std::string help;   ///< one line: what it is and which key=value parameters it takes
  /// Makes the controller for the full name; throws io::ConfigError for a bad argument.
  std::function<std::unique_ptr<Controller>(const std::string& name, const Model& model)> make;

  bool Matches(const std::string& name) const;
};

class ControllerRegistry {
 public:
  /// Later families never shadow earlier ones: the first match wins.
  void Add(ControllerSpec spec);

  /// The spec whose prefix matches `name`, null if none.
  const ControllerSpec* Find(const std::string& name) const;
  /// Makes `name`; throws io::ConfigError "--controller: unknown controller '<name>' (known: ...)".
  std::unique_ptr<Controller> Make(const std::string& name, const Model& model) const;

  const std::vector<ControllerSpec>& specs() const { return specs_; }
  /// The usages joined by `separator`, e.g. "straight, potential, ompl:<...>".
  std::string Usages(const std::string& separator) const;

 private:
  std::vector<ControllerSpec> specs_;
};

}  // namespace vp::core
