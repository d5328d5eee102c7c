#pragma once
/// The version of the `vertiport` binary: the project version (CMakeLists.txt) and the git
/// commit it was built from (taken at build time by cmake/VpGitVersion.cmake).

#include <string>

namespace vp::apps {

/// "vertiport 0.1.0 (285463c)", "vertiport 0.1.0 (285463c-dirty)" (tracked files differed from
/// the commit) or "vertiport 0.1.0 (unknown)" (not built from a git checkout).
std::string VersionLine();
/// The commit alone: "285463c", "285463c-dirty" or "unknown".
std::string VersionCommit();

}  // namespace vp::apps
