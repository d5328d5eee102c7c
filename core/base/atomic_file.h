#pragma once
/// Writing output files so that a reader never sees a half-written one.

#include <fstream>
#include <string>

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
  /// Flushes, closes and renames the temporary onto the final path.
  void Commit();

 private:
  std::string path_;
  std::string temp_path_;
  std::ofstream out_;
  bool committed_ = false;
};

/// Writes a whole string atomically.
void WriteFileAtomically(const std::string& path, const std::string& contents);

/// Creates `dir` (and parents) if needed and checks it is writable; throws naming the dir.
void EnsureWritableDirectory(const std::string& dir);

}  // namespace vp::io
