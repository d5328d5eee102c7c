#include "base/manifested_directory.h"

#include "base/atomic_file.h"
#include "base/config_reader.h"
#include "base/crc32.h"
#include "base/format.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>

namespace vp::io {

namespace fs = std::filesystem;

ManifestedDirectory::ManifestedDirectory(std::string root, Layout layout)
    : root_(std::move(root)), layout_(std::move(layout)) {}

std::string ManifestedDirectory::manifest_path() const {
  return (fs::path(root_) / layout_.manifest).string();
}

bool ManifestedDirectory::has_manifest() const { return fs::exists(manifest_path()); }

void ManifestedDirectory::Save(std::int64_t number, const NamedFiles& files) const {
  const fs::path base = fs::path(root_) / layout_.subdir;
  const std::string name = Format("%0*lld", layout_.digits, static_cast<long long>(number));
  const fs::path final_dir = base / name;
  const fs::path tmp = base / (name + ".tmp." + std::to_string(::getpid()));
  fs::create_directories(base);
  fs::remove_all(tmp);
  fs::create_directory(tmp);
  nlohmann::json manifest;
  manifest["format"] = 1;
  manifest["directory"] = layout_.subdir + "/" + name;
  manifest[layout_.counter] = number;
  try {
    for (const auto& [file, bytes] : files) {
      fs::create_directories((tmp / file).parent_path());
      WriteFileDurably((tmp / file).string(), bytes);
      manifest["files"][file] = {{"bytes", bytes.size()}, {"crc32", Crc32(bytes)}};
    }
  } catch (...) {
    std::error_code ec;
    fs::remove_all(tmp, ec);  // give the space back; the manifest still names the last good one
    throw;
  }
  SyncPath(tmp.string(), nullptr);
  // Only a directory no manifest names can sit here (left by a kill before the manifest).
  fs::remove_all(final_dir);
  fs::rename(tmp, final_dir);
  SyncParentDirectory(final_dir.string());
  WriteFileAtomically(manifest_path(), manifest.dump(2) + "\n");
  for (const auto& entry : fs::directory_iterator(base)) {
    if (entry.path().filename() != name) fs::remove_all(entry.path());
  }
}

std::optional<ManifestedDirectory::Snapshot> ManifestedDirectory::Read() const {
  const std::string path = manifest_path();
  if (!fs::exists(path)) return std::nullopt;
  auto fail = [&path](const std::string& what) { throw ConfigError(path + ": " + what); };
  nlohmann::json m;
  {
    std::ifstream in(path);
    m = nlohmann::json::parse(in, nullptr, /*allow_exceptions=*/false);
  }
  if (m.is_discarded() || !m.is_object()) fail("manifest: malformed JSON");
  const std::string& counter = layout_.counter;
  if (!m.contains(counter) || !m[counter].is_number_integer() || !m.contains("directory") ||
      !m["directory"].is_string() || !m.contains("files") || !m["files"].is_object()) {
    fail("manifest: malformed (needs " + counter + ", directory, files)");
  }
  Snapshot s;
  s.number = m[counter].get<std::int64_t>();
  if (s.number < 0) fail(counter + ": value " + std::to_string(s.number) + " is negative");
  const std::string sub = m["directory"].get<std::string>();
  if (sub.rfind(layout_.subdir + "/", 0) != 0 || sub.find("..") != std::string::npos) {
    fail("directory: value '" + sub + "' is not under " + layout_.subdir + "/");
  }
  s.directory = (fs::path(root_) / sub).string();
  for (const auto& [name, entry] : m["files"].items()) {
    if (name.empty() || name[0] == '/' || name.find("..") != std::string::npos || !entry.is_object() ||
        !entry.contains("bytes") || !entry["bytes"].is_number_unsigned() || !entry.contains("crc32") ||
        !entry["crc32"].is_number_unsigned()) {
      fail("files." + name + ": malformed entry (needs bytes and crc32)");
    }
    const fs::path file = fs::path(s.directory) / name;
    const std::uint64_t want_bytes = entry["bytes"].get<std::uint64_t>();
    std::error_code ec;
    const std::uintmax_t size = fs::file_size(file, ec);
    std::ifstream in(file, std::ios::binary);
    if (ec || !in) throw ConfigError(file.string() + ": checkpoint file: missing");
    std::string bytes;
    // Read only what the manifest promises (a larger file fails the size check unread).
    if (size == want_bytes) bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    if (size != want_bytes || bytes.size() != want_bytes || Crc32(bytes) != entry["crc32"].get<std::uint64_t>()) {
      throw ConfigError(file.string() + ": checkpoint file: size or CRC-32 differs from " + path +
                        " (corrupt checkpoint)");
    }
    s.files.emplace_back(name, std::move(bytes));
  }
  return s;
}

}  // namespace vp::io
