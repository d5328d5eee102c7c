#pragma once
/// Snapshots of a long run (a trainer's checkpoints, a federation's rounds) that survive a kill
/// at any instruction: a manifest written last names the one complete snapshot directory.

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vp::io {

/// Files by relative path ("model.pt", "clients/a/state.json") and their bytes.
using NamedFiles = std::vector<std::pair<std::string, std::string>>;

/// The layout under a run's directory `root`:
///   <root>/<manifest>              {"format": 1, "<counter>": n, "directory": "<subdir>/<n>",
///                                   "files": {name: {"bytes", "crc32"}}}
///   <root>/<subdir>/<n, zero-padded to `digits`>/<files>
/// Save() writes every file of snapshot n into `<subdir>/<n>.tmp.<pid>/` and fsyncs it, renames
/// the directory into place, then renames the new manifest over the old one; only after that are
/// other snapshot directories deleted. So a kill at any instruction leaves the manifest naming a
/// complete directory (the new or the previous one), and every failed write throws
/// (std::runtime_error naming the file). Read() checks each file against the manifest's size
/// and CRC-32: a manifest or file that does not check out is bad input (ConfigError).
class ManifestedDirectory {
 public:
  struct Layout {
    std::string manifest;  ///< file name in root, e.g. "checkpoint.json"
    std::string subdir;    ///< e.g. "checkpoints"
    std::string counter;   ///< manifest key of the snapshot's number, e.g. "iteration"
    int digits = 8;        ///< width of the snapshot directory's name
  };
  struct Snapshot {
    std::int64_t number = 0;
    std::string directory;  ///< <root>/<subdir>/<n>: where the files are (for messages)
    NamedFiles files;       ///< in the manifest's (sorted) order
  };

  ManifestedDirectory(std::string root, Layout layout);

  /// Writes snapshot `number` and makes it the manifest's.
  void Save(std::int64_t number, const NamedFiles& files) const;
  /// The manifest's snapshot, every file checked; nullopt if there is no manifest.
  std::optional<Snapshot> Read() const;

  std::string manifest_path() const;
  bool has_manifest() const;

 private:
  std::string root_;
  Layout layout_;
};

}  // namespace vp::io
