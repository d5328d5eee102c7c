#pragma once
/// Writing output files so that a reader never sees a half-written one.

#include <fstream>
#include <string>
#include <vector>

namespace vp::io {

/// Writes to `<path>.tmp.<pid>` and renames it onto `path` on Commit(). If the object dies
/// without Commit() (an exception, an early return), the temporary is removed and `path` is
/// left as it was. Throws std::runtime_error naming the path when it cannot be opened or written.
class AtomicFile {
 public:
  explicit AtomicFile(std::string path, std::ios::openmode mode = std::ios::out);
  ~AtomicFile();
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  const std::string& temp_path() const { return temp_path_; }
  /// Flushes, checks every write succeeded, fsyncs, closes and renames the temporary onto the
  /// final path; throws (and removes the temporary) if anything failed (ENOSPC, EIO).
  void Commit();

 private:
  std::string path_;
  std::string temp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

/// fsync()s a file or directory; false (reason in `why`, if given) when that fails.
bool SyncPath(const std::string& path, std::string* why);
/// fsync()s the directory holding `path`, so that a rename into it survives a power cut.
void SyncParentDirectory(const std::string& path);

/// Writes a whole string atomically.
void WriteFileAtomically(const std::string& path, const std::string& contents);

/// Writes `bytes` to `path` (in place) and fsync()s it; throws std::runtime_error naming the
/// file if any step fails (a checkpoint file inside a staging directory that is renamed later).
void WriteFileDurably(const std::string& path, const std::string& bytes);

/// Creates `dir` (and parents) if needed and checks it is writable; throws ConfigError naming
/// the dir (an output directory that cannot be written is bad input).
void EnsureWritableDirectory(const std::string& dir);

/// The output directory of a run that may be resumed (`train`, `train --federated`): created and
/// checked like EnsureWritableDirectory. A fresh run (not `resume`) must not mix its files with
/// another run's: a non-empty `dir` is refused (ConfigError naming --out) unless `force`, and
/// then the run's own files and directories, `own` (names in `dir`), are removed; anything else
/// in `dir` is left.
void PrepareRunDirectory(const std::string& dir, bool resume, bool force, const std::vector<std::string>& own);

/// An output directory a command owns as a whole. Files go into a fresh staging directory
/// `<dir>.tmp.<pid>` beside it; Commit() renames it onto `dir` in one step, so `dir` holds the
/// files of exactly one run, never a mix. A non-empty `dir` is refused (ConfigError) unless
/// `replace` (`--force`), in which case the old one is swapped out and deleted on Commit().
/// Without Commit() the staging directory is removed.
class OutputDirectory {
 public:
  OutputDirectory(std::string dir, bool replace, const std::string& option = "--out");
  ~OutputDirectory();
  OutputDirectory(const OutputDirectory&) = delete;
  OutputDirectory& operator=(const OutputDirectory&) = delete;

  /// Where to write now (the staging directory).
  const std::string& staging() const { return staging_; }
  const std::string& final_path() const { return dir_; }
  void Commit();

 private:
  void CheckTarget() const;
  std::string dir_, staging_, option_;
  bool replace_ = false;
  bool committed_ = false;
};

}  // namespace vp::io
