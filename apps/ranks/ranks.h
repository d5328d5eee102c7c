#pragma once
/// The processes of one run (`bench`, `train --federated`). Started by `mpirun -np N` (Open MPI),
/// the N ranks share the work and rank 0 gathers it; started directly, one process does
/// everything. mpi.h stays inside ranks_mpi.cc (ranks_serial.cc when the build found no MPI).

#include <string>
#include <vector>

namespace vp::ranks {

class Ranks {
 public:
  /// Joins the MPI job when the process was started by an MPI launcher (its environment says
  /// so), else stands alone. Throws std::runtime_error if launched by mpirun in a build without
  /// MPI (every rank would otherwise run the whole suite and write the same directory).
  Ranks();
  ~Ranks();
  Ranks(const Ranks&) = delete;
  Ranks& operator=(const Ranks&) = delete;

  int rank() const { return rank_; }
  int size() const { return size_; }
  bool root() const { return rank_ == 0; }

  /// Collective: the largest `code` over the ranks (0 when every rank is fine).
  int MaxOverRanks(int code) const;
  /// Collective: rank 0 receives every rank's bytes in rank order; the others get nothing.
  std::vector<std::string> GatherToRoot(const std::string& mine) const;
  /// Collective: every rank's `*bytes` becomes rank 0's.
  void Broadcast(std::string* bytes) const;
  /// A work queue of `count` items shared by all ranks. Collective: every rank calls
  /// StartQueue, then NextItem until it returns -1 (each item goes to exactly one rank, to
  /// whichever asks first: a rank with cheap items takes more of them), then EndQueue.
  void StartQueue(long long count);
  /// The next unclaimed item, or -1 when all are claimed; `claimed` (if given) receives how
  /// many items were claimed before this call, over all ranks.
  long long NextItem(long long* claimed = nullptr);
  void EndQueue();

  /// Ends every rank (a rank that failed mid-run must not leave the others waiting).
  [[noreturn]] void Abort(int code) const;

 private:
  int rank_ = 0;
  int size_ = 1;
  bool mpi_ = false;
  long long queue_size_ = 0;
  long long queue_next_ = 0;  // one process: the counter itself
  void* window_ = nullptr;    // MPI: the counter lives in an RMA window on rank 0
};

/// True when the environment shows an MPI launcher (Open MPI, PMIx, PMI).
bool LaunchedByMpi();

}  // namespace vp::ranks
