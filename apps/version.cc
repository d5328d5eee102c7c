// The only source that includes the generated header: a new commit recompiles this file alone.
#include "apps/version.h"

#include "vp_git_version.h"

namespace vp::apps {

std::string VersionCommit() { return VP_GIT_COMMIT; }

std::string VersionLine() { return std::string("vertiport ") + VP_VERSION + " (" + VP_GIT_COMMIT + ")"; }

}  // namespace vp::apps
