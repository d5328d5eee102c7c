#include "apps/ranks/ranks.h"

#include <cstdlib>

namespace vp::ranks {

bool LaunchedByMpi() {
  for (const char* name : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"}) {
    if (std::getenv(name)) return true;
  }
  return false;
}

}  // namespace vp::ranks
