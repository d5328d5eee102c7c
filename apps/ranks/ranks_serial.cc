// Built when CMake found no MPI: always one process.
#include "apps/ranks/ranks.h"

#include <cstdlib>
#include <stdexcept>

namespace vp::ranks {

Ranks::Ranks() {
  if (LaunchedByMpi()) {
    throw std::runtime_error(
        "vertiport: started by an MPI launcher, but this build has no MPI (install "
        "libopenmpi-dev and rebuild)");
  }
}

Ranks::~Ranks() = default;

int Ranks::MaxOverRanks(int code) const { return code; }

std::vector<std::string> Ranks::GatherToRoot(const std::string& mine) const { return {mine}; }

void Ranks::Broadcast(std::string*) const {}

void Ranks::StartQueue(long long count) {
  queue_size_ = count;
  queue_next_ = 0;
}

long long Ranks::NextItem(long long* claimed) {
  const long long item = queue_next_++;
  if (claimed) *claimed = item < queue_size_ ? item : queue_size_;
  return item < queue_size_ ? item : -1;
}

void Ranks::EndQueue() {}

void Ranks::Abort(int code) const { std::exit(code); }

}  // namespace vp::ranks
