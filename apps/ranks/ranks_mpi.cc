// The only source that includes mpi.h.
#include "apps/ranks/ranks.h"

#include <mpi.h>

#include <algorithm>
#include <cstdlib>

namespace vp::ranks {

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

void Ranks::Broadcast(std::string* bytes) const {
  if (!mpi_) return;
  unsigned long long size = bytes->size();
  MPI_Bcast(&size, 1, MPI_UNSIGNED_LONG_LONG, 0, MPI_COMM_WORLD);
  bytes->resize(size);
  // Counts are ints: a model of up to 2 GiB per message.
  MPI_Bcast(bytes->data(), static_cast<int>(size), MPI_BYTE, 0, MPI_COMM_WORLD);
}

void Ranks::StartQueue(long long count) {
  queue_size_ = count;
  queue_next_ = 0;
  if (!mpi_) return;
  // One long long on rank 0, incremented with MPI_Fetch_and_op (atomic, no target action).
  auto* win = new MPI_Win;
  long long* base = nullptr;
  MPI_Win_allocate(root() ? sizeof(long long) : 0, sizeof(long long), MPI_INFO_NULL, MPI_COMM_WORLD, &base, win);
  if (root()) *base = 0;
  MPI_Barrier(MPI_COMM_WORLD);
  MPI_Win_lock_all(0, *win);
  window_ = win;
}

long long Ranks::NextItem(long long* claimed) {
  long long item = queue_next_;
  if (mpi_) {
    const long long one = 1;
    MPI_Win& win = *static_cast<MPI_Win*>(window_);
    MPI_Fetch_and_op(&one, &item, MPI_LONG_LONG, 0, 0, MPI_SUM, win);
    MPI_Win_flush(0, win);
  } else {
    ++queue_next_;
  }
  if (claimed) *claimed = std::min(item, queue_size_);
  return item < queue_size_ ? item : -1;
}

void Ranks::EndQueue() {
  if (!mpi_ || !window_) return;
  auto* win = static_cast<MPI_Win*>(window_);
  MPI_Win_unlock_all(*win);
  MPI_Win_free(win);
  delete win;
  window_ = nullptr;
}

void Ranks::Abort(int code) const {
  if (mpi_) MPI_Abort(MPI_COMM_WORLD, code);
  std::exit(code);
}

}  // namespace vp::ranks
