#pragma once
/// Reader of policy files (the LibTorch zip archive SavePolicy writes) that hands no byte of the
/// file to LibTorch. LibTorch's own loader trusts its input: fuzzing found a 4-byte memo index
/// in the pickle that makes its unpickler allocate 22 GB (Unpickler::setInput), and its
/// unpickler indexes its stacks unchecked and compiles the archive's TorchScript code. Internal
/// to learning/; no torch in this header.

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

namespace vp::learning {

enum class StoredType { kFloat32, kFloat64, kInt64, kUInt8 };

/// One tensor of the file: its element type, sizes and elements (contiguous, little-endian).
struct StoredTensor {
  StoredType type = StoredType::kFloat32;
  std::vector<std::int64_t> sizes;
  std::string bytes;  ///< numel * element size bytes
};

std::int64_t ElementBytes(StoredType type);
const char* ToString(StoredType type);

/// Reads every tensor of a policy file, by module path ("actor.0.weight", "arch"). Checks the
/// zip container (size, structure, every record's CRC-32), the pickled module tree (only the
/// opcodes LibTorch's writer emits, memo indices in order, bounded nesting; nothing is called
/// or compiled) and each tensor's bounds within its storage record. Throws io::ConfigError
/// "<path>: <part>: <what>" on any of these.
std::map<std::string, StoredTensor> ReadPolicyTensors(const std::string& path);

/// The same for an archive already in memory (a checkpoint file whose manifest CRC was checked);
/// `where` names it in the messages.
std::map<std::string, StoredTensor> ReadArchiveTensors(const std::string& where, const std::string& bytes);

/// False if a floating-point tensor holds NaN or an infinity (integer tensors: true).
bool AllFinite(const StoredTensor& t);
/// True if any element is below zero.
bool AnyNegative(const StoredTensor& t);

/// The elements of `t` as T (the caller has checked that T is its type).
template <typename T>
std::vector<T> Elements(const StoredTensor& t) {
  std::vector<T> v(t.bytes.size() / sizeof(T));
  if (!v.empty()) std::memcpy(v.data(), t.bytes.data(), v.size() * sizeof(T));
  return v;
}

}  // namespace vp::learning
