#include "base/atomic_file.h"

#include "base/config_reader.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <stdexcept>

namespace vp::io {

AtomicFile::AtomicFile(std::string path, std::ios::openmode mode)
    : path_(std::move(path)), temp_path_(path_ + ".tmp." + std::to_string(::getpid())) {
  out_.open(temp_path_, mode | std::ios::out | std::ios::trunc);
  if (!out_) {
    // The path the user named cannot be written (no such directory, no permission): bad input.
    throw ConfigError(path_ + ": output file: cannot open for writing (" + std::strerror(errno) + ")");
  }
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::remove(temp_path_.c_str());
  }
}

void AtomicFile::Commit() {
  out_.flush();
  bool ok = bool(out_);
  errno = 0;
  out_.close();
  ok = ok && !out_.fail();
  std::string why = errno ? std::strerror(errno) : "stream error, e.g. no space left on device";
  // The data must be on disk before the rename makes it visible under the final name.
  if (ok && !SyncPath(temp_path_, &why)) ok = false;
  if (!ok || std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    if (ok) why = std::strerror(errno);
    std::remove(temp_path_.c_str());
    committed_ = true;
    throw std::runtime_error(path_ + ": writing failed (" + why + ")");
  }
  committed_ = true;
  SyncParentDirectory(path_);
}

bool SyncPath(const std::string& path, std::string* why) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0 || ::fsync(fd) != 0) {
    if (why) *why = std::strerror(errno);
    if (fd >= 0) ::close(fd);
    return false;
  }
  ::close(fd);
  return true;
}

void SyncParentDirectory(const std::string& path) {
  std::filesystem::path parent = std::filesystem::path(path).parent_path();
  if (parent.empty()) parent = ".";
  SyncPath(parent.string(), nullptr);  // best effort: some file systems refuse fsync on dirs
}

void WriteFileDurably(const std::string& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  out.close();
  std::string why = "write failed (no space left on device?)";
  if (out.fail() || !SyncPath(path, &why)) {
    throw std::runtime_error(path + ": cannot write checkpoint file (" + why + ")");
  }
}

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  AtomicFile file(path, std::ios::binary);
  file.stream() << contents;
  file.Commit();
}

void EnsureWritableDirectory(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec || !std::filesystem::is_directory(dir)) {
    throw ConfigError(dir + ": output directory: cannot create (" +
                      (ec ? ec.message() : std::string("exists and is not a directory")) + ")");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    throw ConfigError(dir + ": output directory: not writable (" + std::strerror(errno) + ")");
  }
}

void PrepareRunDirectory(const std::string& dir, bool resume, bool force, const std::vector<std::string>& own) {
  EnsureWritableDirectory(dir);
  if (resume || std::filesystem::is_empty(dir)) return;
  if (!force) {
    throw ConfigError("--out: " + dir +
                      ": directory is not empty (another run's files); pass --resume to "
                      "continue it, --force to replace it, or choose a new one");
  }
  for (const std::string& name : own) std::filesystem::remove_all(std::filesystem::path(dir) / name);
}

OutputDirectory::OutputDirectory(std::string dir, bool replace, const std::string& option)
    : dir_(std::move(dir)), option_(option), replace_(replace) {
  namespace fs = std::filesystem;
  while (dir_.size() > 1 && dir_.back() == '/') dir_.pop_back();
  if (dir_.empty()) throw ConfigError(option_ + ": value: empty path");
  CheckTarget();
  fs::path parent = fs::path(dir_).parent_path();
  if (parent.empty()) parent = ".";
  EnsureWritableDirectory(parent.string());
  staging_ = dir_ + ".tmp." + std::to_string(::getpid());
  std::error_code ec;
  fs::remove_all(staging_, ec);
  if (!fs::create_directory(staging_, ec)) {
    throw ConfigError(staging_ + ": output directory: cannot create (" + ec.message() + ")");
  }
}

void OutputDirectory::CheckTarget() const {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(dir_, ec);
  if (!fs::exists(st)) return;
  if (!fs::is_directory(st)) {
    throw ConfigError(option_ + ": " + dir_ + ": exists and is not a directory");
  }
  if (!replace_ && !fs::is_empty(dir_, ec)) {
    throw ConfigError(option_ + ": " + dir_ +
                      ": directory is not empty (it holds another run's files); "
                      "choose a new one or pass --force to replace it");
  }
}

OutputDirectory::~OutputDirectory() {
  if (!committed_) {
    std::error_code ec;
    std::filesystem::remove_all(staging_, ec);
  }
}

void OutputDirectory::Commit() {
  namespace fs = std::filesystem;
  SyncPath(staging_, nullptr);
  CheckTarget();  // another process may have filled it meanwhile
  std::error_code ec;
  std::string old;
  if (fs::exists(fs::symlink_status(dir_, ec)) && !fs::is_empty(dir_, ec)) {
    old = dir_ + ".old." + std::to_string(::getpid());
    fs::remove_all(old, ec);
    if (std::rename(dir_.c_str(), old.c_str()) != 0) {
      throw std::runtime_error(dir_ + ": output directory: cannot move the old one aside (" +
                               std::strerror(errno) + ")");
    }
  }
  // rename() replaces an empty directory in one step.
  if (std::rename(staging_.c_str(), dir_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    if (!old.empty()) std::rename(old.c_str(), dir_.c_str());
    throw std::runtime_error(dir_ + ": output directory: cannot rename " + staging_ +
                             " into place (" + why + ")");
  }
  committed_ = true;
  SyncParentDirectory(dir_);
  if (!old.empty()) fs::remove_all(old, ec);
}

}  // namespace vp::io
