#pragma once
/// The learned policies as controllers: `dream:<policy file>` and `nno:<policy file>`.
/// Deterministic at evaluation (the Gaussian mean), batched over all UAVs of a step. No torch
/// in this header.

#include "core/controller.h"
#include "core/controller_registry.h"

#include <memory>
#include <string>

namespace vp::learning {

/// For "dream:<file>" / "nno:<file>" returns the controller, for other names null. Throws
/// io::ConfigError if the file is missing, of the other kind, or built for other observation
/// sizes. `threads`: LibTorch intra-op threads for inference.
std::unique_ptr<core::Controller> MakeLearnedController(const std::string& name, int threads = 1);

/// Adds "dream:<policy file>" and "nno:<policy file>" to `registry` (1 inference thread).
void AddLearnedControllers(core::ControllerRegistry* registry);

}  // namespace vp::learning
