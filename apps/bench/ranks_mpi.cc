// The only source that includes mpi.h.
#include "apps/bench/ranks.h"

#include <mpi.h>

#include <cstdlib>

namespace vp::bench {

Ranks::Ranks() {
  if (!LaunchedByMpi()) return;  // a plain process: no MPI_Init, no launcher needed
  int initialised = 0;
  MPI_Initialized(&initialised);
  if (!initialised) MPI_Init(nullptr, nullptr);
  mpi_ = true;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
}

Ranks::~Ranks() {
  if (mpi_) MPI_Finalize();
}

int Ranks::MaxOverRanks(int code) const {
  if (!mpi_) return code;
  int out = code;
  MPI_Allreduce(&code, &out, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
  return out;
}

std::vector<std::string> Ranks::GatherToRoot(const std::string& mine) const {
  if (!mpi_) return {mine};
  // Sizes first, then the bytes; every rank's share is well below 2 GiB (int counts).
  int my_size = static_cast<int>(mine.size());
  std::vector<int> sizes(root() ? size_ : 0);
  MPI_Gather(&my_size, 1, MPI_INT, sizes.data(), 1, MPI_INT, 0, MPI_COMM_WORLD);
  std::vector<int> offsets(sizes.size(), 0);
  int total = 0;
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    offsets[i] = total;
    total += sizes[i];
  }
  std::string all(root() ? total : 0, '\0');
  MPI_Gatherv(mine.data(), my_size, MPI_BYTE, all.data(), sizes.data(), offsets.data(), MPI_BYTE, 0,
              MPI_COMM_WORLD);
  std::vector<std::string> out;
  for (std::size_t i = 0; i < sizes.size(); ++i) out.push_back(all.substr(offsets[i], sizes[i]));
  return out;
}

void Ranks::Abort(int code) const {
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

}  // namespace vp::bench
