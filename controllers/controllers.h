#pragma once
/// Every controller of the build by command-line name (SPEC section 7), in one registry
/// (core/controller_registry.h): "straight", "potential", "ompl:<planner>", "replay:<file>"
/// (planners/) and, when learning/ is built, "dream:<policy file>" and "nno:<policy file>". The
/// `vertiport` commands and the Python module make their controllers through it, so both know
/// the same names and give the same error for an unknown one. The safety layer is a decorator
/// on top (safety::WithSafety).

#include "core/controller_registry.h"

namespace vp::controllers {

/// The registry, built once.
const core::ControllerRegistry& Registry();

/// Whether the learned controllers are in it (the build has learning/).
bool WithLearning();

}  // namespace vp::controllers
