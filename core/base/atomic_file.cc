#include "core/base/atomic_file.h"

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
    throw std::runtime_error(path_ + ": cannot open for writing (" + std::strerror(errno) + ")");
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
  const bool ok = bool(out_);
  out_.close();
  if (!ok || std::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    const std::string why = std::strerror(errno);
    std::remove(temp_path_.c_str());
    committed_ = true;
    throw std::runtime_error(path_ + ": writing failed (" + why + ")");
  }
  committed_ = true;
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
    throw std::runtime_error(dir + ": cannot create output directory (" +
                             (ec ? ec.message() : std::string("not a directory")) + ")");
  }
  if (::access(dir.c_str(), W_OK) != 0) {
    throw std::runtime_error(dir + ": output directory is not writable");
  }
}

}  // namespace vp::io
