// Built when CMake found no MPI: always one process.
#include "apps/bench/ranks.h"

#include <cstdlib>
#include <stdexcept>

namespace vp::bench {

Ranks::Ranks() {
  if (LaunchedByMpi()) {
    throw std::runtime_error(
        "vertiport bench: started by an MPI launcher, but this build has no MPI (install "
        "libopenmpi-dev and rebuild)");
  }
}

Ranks::~Ranks() = default;

int Ranks::MaxOverRanks(int code) const { return code; }

std::vector<std::string> Ranks::GatherToRoot(const std::string& mine) const { return {mine}; }

void Ranks::Abort(int code) const { std::exit(code); }

}  // namespace vp::bench
