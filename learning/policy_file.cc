#include "learning/policy_file.h"

#include "base/config_reader.h"
#include "base/crc32.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <zlib.h>

namespace vp::learning {
namespace {

constexpr std::uint64_t kMaxPolicyBytes = 256u << 20;
// The pickle of a policy is a few KB and its names are short; these bounds keep the reader's
// memory and time linear in a small input (the arena holds one value per opcode).
constexpr std::uint64_t kMaxPickleBytes = 1u << 20;
constexpr std::size_t kMaxNameBytes = 256;
constexpr std::size_t kMaxEntries = 10000;

template <typename T>
T Le(const std::string& b, std::uint64_t at) {
  T v = 0;
  for (std::size_t i = 0; i < sizeof(T); ++i) {
    v |= static_cast<T>(static_cast<unsigned char>(b[at + i])) << (8 * i);
  }
  return v;
}

// ---- The zip container. LibTorch's reader skips CRC checks (miniz is built with
// MINIZ_DISABLE_ZIP_READER_CRC32_CHECKS), so a flipped byte in a weight would load silently.
// Returns every record's (inflated) bytes by name.
std::string ReadWholeFile(const std::string& path) {
  auto fail = [&path](const std::string& what) -> void {
    throw io::ConfigError(path + ": zip container: " + what);
  };
  std::error_code ec;
  const std::uintmax_t size = std::filesystem::file_size(path, ec);
  if (ec) fail("cannot read its size (" + ec.message() + ")");
  if (size > kMaxPolicyBytes) fail("file of " + std::to_string(size) + " bytes exceeds 256 MiB");
  std::ifstream in(path, std::ios::binary);
  std::string b(static_cast<std::size_t>(size), '\0');
  if (!in.read(b.data(), static_cast<std::streamsize>(b.size()))) fail("read error");
  return b;
}

// `path` names the archive in messages; `b` is its bytes.
std::map<std::string, std::string> ReadZip(const std::string& path, const std::string& b) {
  auto fail = [&path](const std::string& what) -> void {
    throw io::ConfigError(path + ": zip container: " + what);
  };
  const std::uint64_t n = b.size();
  if (n > kMaxPolicyBytes) fail("archive of " + std::to_string(n) + " bytes exceeds 256 MiB");
  if (n < 22) fail("too short for a zip file");
  std::uint64_t eocd = n - 22;
  const std::uint64_t stop = n > 22 + 65535 ? n - 22 - 65535 : 0;
  while (Le<std::uint32_t>(b, eocd) != 0x06054b50u) {
    if (eocd == stop) fail("no end-of-central-directory record");
    --eocd;
  }
  std::uint64_t entries = Le<std::uint16_t>(b, eocd + 10);
  std::uint64_t cd_size = Le<std::uint32_t>(b, eocd + 12);
  std::uint64_t cd = Le<std::uint32_t>(b, eocd + 16);
  if (entries == 0xFFFF || cd_size == 0xFFFFFFFFu || cd == 0xFFFFFFFFu) {
    // Zip64: the real figures are in the zip64 record the locator points to.
    if (eocd < 20 || Le<std::uint32_t>(b, eocd - 20) != 0x07064b50u) fail("bad zip64 locator");
    const std::uint64_t z = Le<std::uint64_t>(b, eocd - 20 + 8);
    if (z > n - 56 || Le<std::uint32_t>(b, z) != 0x06064b50u) fail("bad zip64 record");
    entries = Le<std::uint64_t>(b, z + 32);
    cd_size = Le<std::uint64_t>(b, z + 40);
    cd = Le<std::uint64_t>(b, z + 48);
  }
  if (cd > n || cd_size > n - cd) fail("central directory outside the file");
  if (entries == 0 || entries > cd_size / 46) fail("implausible entry count " + std::to_string(entries));
  std::map<std::string, std::string> records;
  std::uint64_t expanded = 0;
  std::uint64_t at = cd;
  for (std::uint64_t k = 0; k < entries; ++k) {
    if (at + 46 > cd + cd_size || Le<std::uint32_t>(b, at) != 0x02014b50u) {
      fail("central directory entry " + std::to_string(k) + " is malformed");
    }
    const auto method = Le<std::uint16_t>(b, at + 10);
    const auto crc = Le<std::uint32_t>(b, at + 16);
    const std::uint64_t csize = Le<std::uint32_t>(b, at + 20);
    const std::uint64_t usize = Le<std::uint32_t>(b, at + 24);
    const std::uint64_t name_len = Le<std::uint16_t>(b, at + 28);
    const std::uint64_t extra_len = Le<std::uint16_t>(b, at + 30);
    const std::uint64_t comment_len = Le<std::uint16_t>(b, at + 32);
    const std::uint64_t local = Le<std::uint32_t>(b, at + 42);
    if (at + 46 + name_len > n) fail("central directory entry " + std::to_string(k) + " is malformed");
    const std::string name = b.substr(at + 46, name_len);
    if (!(method == 0 && csize == usize) && method != 8) {
      fail("entry '" + name + "' uses compression method " + std::to_string(method) +
           " (policy files store or deflate)");
    }
    // All records together, not only each, stay within the bound.
    expanded += usize;
    if (expanded > kMaxPolicyBytes) fail("entry '" + name + "' would expand beyond 256 MiB");
    if (local > n - 30 || Le<std::uint32_t>(b, local) != 0x04034b50u) {
      fail("entry '" + name + "' has no local header");
    }
    const std::uint64_t data =
        local + 30 + Le<std::uint16_t>(b, local + 26) + Le<std::uint16_t>(b, local + 28);
    if (data > n || csize > n - data) fail("entry '" + name + "' extends past the end of the file");
    std::string bytes;
    if (method == 0) {
      bytes = b.substr(data, usize);
    } else {
      // Deflated entries (LibTorch compresses its code records): inflate, then check.
      bytes.assign(static_cast<std::size_t>(usize), '\0');
      z_stream z{};
      if (inflateInit2(&z, -MAX_WBITS) != Z_OK) fail("cannot start zlib");
      z.next_in = reinterpret_cast<unsigned char*>(const_cast<char*>(b.data())) + data;
      z.avail_in = static_cast<uInt>(csize);
      z.next_out = reinterpret_cast<unsigned char*>(bytes.data());
      z.avail_out = static_cast<uInt>(usize);
      const int rc = inflate(&z, Z_FINISH);
      const std::uint64_t produced = z.total_out;
      inflateEnd(&z);
      if (rc != Z_STREAM_END || produced != usize) fail("entry '" + name + "' does not inflate");
    }
    const std::uint32_t actual = io::Crc32(bytes);
    if (actual != crc) {
      fail("entry '" + name + "' fails its CRC-32 check (stored " + std::to_string(crc) +
           ", computed " + std::to_string(actual) + "): the file is corrupt");
    }
    if (!records.emplace(name, std::move(bytes)).second) fail("entry '" + name + "' appears twice");
    at += 46 + name_len + extra_len + comment_len;
  }
  return records;
}

// ---- The pickled module tree (protocol 2, as torch::save writes it): objects of class
// `__torch__[...].Module` whose state maps attribute names to submodules, tensors
// (torch._utils._rebuild_tensor_v2 of a persistent storage id) or the `training` flag. Values
// live in an arena and the memo holds indices, so a shared or even cyclic value costs nothing;
// the walk that flattens the tree is bounded in depth, entries and name length.

struct Value {
  enum Kind { kNone, kBool, kInt, kString, kTuple, kDict, kGlobal, kObject, kStorage, kTensor };
  Kind kind = kNone;
  std::int64_t i = 0;          // int, bool; storage: numel; tensor: storage offset
  std::string s;               // string; global "module name"; object: class; storage: key
  std::vector<std::size_t> v;  // tuple items; dict keys and values alternating; object: state;
                               // tensor: storage, sizes tuple, strides tuple
  StoredType type = StoredType::kFloat32;  // storage
};

const char* KindName(Value::Kind k) {
  static const char* const names[] = {"None", "bool", "int", "string", "tuple",
                                      "dict", "global", "object", "storage", "tensor"};
  return names[k];
}

class Unpickler {
 public:
  Unpickler(const std::string& path, const std::string& bytes) : path_(path), b_(bytes) {}

  // Runs the pickle; returns the arena index of the root value.
  std::size_t Run() {
    if (Byte() != 0x80 || Byte() != 2) Fail("not a protocol-2 pickle");
    for (;;) {
      const std::uint64_t op_at = at_;
      const unsigned char op = Byte();
      switch (op) {
        case '.':  // STOP
          if (stack_.size() != 1 || !marks_.empty()) Fail("STOP with " + std::to_string(stack_.size()) + " values");
          return stack_.back();
        case '(': marks_.push_back(stack_.size()); break;  // MARK
        case 'N': Push(New(Value::kNone)); break;
        case 0x88: case 0x89: {  // NEWTRUE, NEWFALSE
          const std::size_t k = New(Value::kBool);
          arena_[k].i = op == 0x88;
          Push(k);
        } break;
        case 'K': PushInt(Byte()); break;  // BININT1
        case 'M': PushInt(Read(2)); break;  // BININT2
        case 'J': PushInt(static_cast<std::int32_t>(Read(4))); break;  // BININT
        case 0x8a: {  // LONG1 (LibTorch writes 8-byte ones only)
          if (Byte() != 8) Fail("LONG1 of other than 8 bytes");
          PushInt(static_cast<std::int64_t>(Read(8)));
        } break;
        case 'X': {  // BINUNICODE
          const std::uint64_t len = Read(4);
          if (len > b_.size() - at_) Fail("string of " + std::to_string(len) + " bytes past the end");
          const std::size_t k = New(Value::kString);
          arena_[k].s = b_.substr(at_, len);
          at_ += len;
          Push(k);
        } break;
        case 'c': {  // GLOBAL "module\nname\n"
          const std::size_t k = New(Value::kGlobal);
          arena_[k].s = Line() + " ";
          arena_[k].s += Line();
          Push(k);
        } break;
        case ')': Push(New(Value::kTuple)); break;  // EMPTY_TUPLE
        case '}': Push(New(Value::kDict)); break;   // EMPTY_DICT
        case 't': {  // TUPLE
          const std::size_t start = PopMark();
          const std::size_t k = New(Value::kTuple);
          arena_[k].v.assign(stack_.begin() + static_cast<std::ptrdiff_t>(start), stack_.end());
          stack_.resize(start);
          Push(k);
        } break;
        case 'u': {  // SETITEMS
          const std::size_t start = PopMark();
          if (start == 0 || (stack_.size() - start) % 2 != 0) Fail("SETITEMS without a dict or with an odd count");
          Value& dict = arena_[stack_[start - 1]];
          if (dict.kind != Value::kDict) Fail("SETITEMS on a " + std::string(KindName(dict.kind)));
          dict.v.insert(dict.v.end(), stack_.begin() + static_cast<std::ptrdiff_t>(start), stack_.end());
          stack_.resize(start);
        } break;
        case 'q': Memo(Byte()); break;     // BINPUT
        case 'r': Memo(Read(4)); break;    // LONG_BINPUT
        case 'h': Get(Byte()); break;      // BINGET
        case 'j': Get(Read(4)); break;     // LONG_BINGET
        case 0x81: {  // NEWOBJ: cls(*args) for a module class, with no arguments
          const std::size_t args = Pop(Value::kTuple);
          const std::size_t cls = Pop(Value::kGlobal);
          const std::string name = arena_[cls].s;
          if (!arena_[args].v.empty() || name.rfind("__torch__", 0) != 0 ||
              name.size() < 7 || name.compare(name.size() - 7, 7, " Module") != 0) {
            Fail("object of class '" + name + "'");
          }
          const std::size_t k = New(Value::kObject);
          arena_[k].s = name;
          Push(k);
        } break;
        case 'b': {  // BUILD: the object's state
          const std::size_t state = Pop(Value::kDict);
          if (stack_.empty() || arena_[stack_.back()].kind != Value::kObject || !arena_[stack_.back()].v.empty()) {
            Fail("BUILD without an object to build");
          }
          arena_[stack_.back()].v = {state};
        } break;
        case 'Q': Persistent(); break;  // BINPERSID
        case 'R': Reduce(); break;      // REDUCE
        default:
          at_ = op_at;
          Fail("opcode " + std::to_string(op) + " (not written by LibTorch)");
      }
    }
  }

  // Adds the tensors of module object `k` under `prefix` to `out`.
  void Flatten(std::size_t k, const std::string& prefix, int depth,
               std::map<std::string, std::size_t>* out) {
    const Value& obj = arena_[k];
    if (obj.kind != Value::kObject || obj.v.size() != 1) Fail("module " + prefix + " is not a built object");
    if (depth > 8) Fail("modules nested deeper than 8");
    const Value& state = arena_[obj.v[0]];
    for (std::size_t i = 0; i + 1 < state.v.size(); i += 2) {
      if (++entries_ > kMaxEntries) Fail("more than " + std::to_string(kMaxEntries) + " module entries");
      const Value& key = arena_[state.v[i]];
      const std::size_t value = state.v[i + 1];
      if (key.kind != Value::kString) Fail("module " + prefix + ": attribute name is a " + KindName(key.kind));
      if (key.s.size() > kMaxNameBytes) Fail("attribute name of " + std::to_string(key.s.size()) + " bytes");
      const std::string name = prefix + key.s;
      switch (arena_[value].kind) {
        case Value::kTensor:
          if (!out->emplace(name, value).second) Fail("tensor '" + name + "' appears twice");
          break;
        case Value::kObject: Flatten(value, name + ".", depth + 1, out); break;
        case Value::kBool: break;  // training
        default: Fail("attribute '" + name + "' is a " + KindName(arena_[value].kind));
      }
    }
  }

  const Value& at(std::size_t k) const { return arena_[k]; }

  [[noreturn]] void Fail(const std::string& what) const {
    throw io::ConfigError(path_ + ": data.pkl: " + what + " (at byte " + std::to_string(at_) + ")");
  }

 private:
  unsigned char Byte() {
    if (at_ >= b_.size()) Fail("ends early");
    return static_cast<unsigned char>(b_[at_++]);
  }
  std::uint64_t Read(int bytes) {
    if (b_.size() - at_ < static_cast<std::uint64_t>(bytes)) Fail("ends early");
    std::uint64_t v = 0;
    for (int i = 0; i < bytes; ++i) v |= std::uint64_t(static_cast<unsigned char>(b_[at_ + i])) << (8 * i);
    at_ += bytes;
    return v;
  }
  std::string Line() {
    const auto end = b_.find('\n', at_);
    if (end == std::string::npos) Fail("ends early");
    std::string s = b_.substr(at_, end - at_);
    at_ = end + 1;
    return s;
  }
  std::size_t New(Value::Kind kind) {
    arena_.emplace_back();
    arena_.back().kind = kind;
    return arena_.size() - 1;
  }
  void Push(std::size_t k) { stack_.push_back(k); }
  void PushInt(std::int64_t v) {
    const std::size_t k = New(Value::kInt);
    arena_[k].i = v;
    Push(k);
  }
  std::size_t Pop(Value::Kind kind) {
    if (stack_.empty()) Fail(std::string("expected a ") + KindName(kind) + " on an empty stack");
    const std::size_t k = stack_.back();
    if (arena_[k].kind != kind) Fail(std::string("expected a ") + KindName(kind) + ", got a " + KindName(arena_[k].kind));
    stack_.pop_back();
    return k;
  }
  std::size_t PopMark() {
    if (marks_.empty()) Fail("no MARK");
    const std::size_t start = marks_.back();
    marks_.pop_back();
    // Values pushed before the MARK may have been popped since (a REDUCE right after it).
    if (start > stack_.size()) Fail("MARK above the stack");
    return start;
  }
  // LibTorch's writer numbers memo entries in order; a later index would grow the memo.
  void Memo(std::uint64_t id) {
    if (stack_.empty()) Fail("memo of an empty stack");
    if (id > memo_.size()) Fail("memo index " + std::to_string(id) + " out of order");
    if (id == memo_.size()) memo_.push_back(stack_.back());
    else memo_[id] = stack_.back();
  }
  void Get(std::uint64_t id) {
    if (id >= memo_.size()) Fail("memo index " + std::to_string(id) + " not set");
    Push(memo_[id]);
  }
  // ('storage', torch.<Type>Storage, key, 'cpu', numel)
  void Persistent() {
    const std::size_t pid = Pop(Value::kTuple);
    const std::vector<std::size_t> f = arena_[pid].v;
    auto is = [&](std::size_t i, Value::Kind kind) { return arena_[f[i]].kind == kind; };
    if (f.size() != 5 || !is(0, Value::kString) || arena_[f[0]].s != "storage" || !is(1, Value::kGlobal) ||
        !is(2, Value::kString) || !is(3, Value::kString) || arena_[f[3]].s != "cpu" || !is(4, Value::kInt) ||
        arena_[f[4]].i < 0) {
      Fail("persistent id is not ('storage', type, key, 'cpu', numel)");
    }
    const std::size_t k = New(Value::kStorage);
    const std::string& type = arena_[f[1]].s;
    if (type == "torch FloatStorage") arena_[k].type = StoredType::kFloat32;
    else if (type == "torch DoubleStorage") arena_[k].type = StoredType::kFloat64;
    else if (type == "torch LongStorage") arena_[k].type = StoredType::kInt64;
    else if (type == "torch ByteStorage") arena_[k].type = StoredType::kUInt8;
    else Fail("storage of type '" + type + "'");
    arena_[k].s = arena_[f[2]].s;
    arena_[k].i = arena_[f[4]].i;
    Push(k);
  }
  void Reduce() {
    const std::size_t args = Pop(Value::kTuple);
    const std::size_t fn = Pop(Value::kGlobal);
    const std::vector<std::size_t> a = arena_[args].v;
    const std::string name = arena_[fn].s;
    if (name == "collections OrderedDict" && a.empty()) {
      Push(New(Value::kDict));
      return;
    }
    if (name != "torch._utils _rebuild_tensor_v2") Fail("call of '" + name + "'");
    // (storage, offset, sizes, strides, requires_grad, backward hooks)
    auto is = [&](std::size_t i, Value::Kind kind) { return arena_[a[i]].kind == kind; };
    if (a.size() != 6 || !is(0, Value::kStorage) || !is(1, Value::kInt) || !is(2, Value::kTuple) ||
        !is(3, Value::kTuple) || !is(4, Value::kBool) || !is(5, Value::kDict)) {
      Fail("tensor arguments are not (storage, offset, sizes, strides, requires_grad, hooks)");
    }
    for (std::size_t t : {a[2], a[3]}) {
      for (std::size_t d : arena_[t].v) {
        if (arena_[d].kind != Value::kInt) Fail("tensor size or stride is a " + std::string(KindName(arena_[d].kind)));
      }
    }
    const std::size_t k = New(Value::kTensor);
    arena_[k].i = arena_[a[1]].i;
    arena_[k].v = {a[0], a[2], a[3]};
    Push(k);
  }

  const std::string& path_;
  const std::string& b_;
  std::uint64_t at_ = 0;
  std::vector<Value> arena_;
  std::vector<std::size_t> stack_, marks_, memo_;
  std::size_t entries_ = 0;
};

}  // namespace

std::int64_t ElementBytes(StoredType type) {
  switch (type) {
    case StoredType::kFloat32: return 4;
    case StoredType::kUInt8: return 1;
    default: return 8;
  }
}

const char* ToString(StoredType type) {
  switch (type) {
    case StoredType::kFloat32: return "Float";
    case StoredType::kFloat64: return "Double";
    case StoredType::kInt64: return "Long";
    case StoredType::kUInt8: return "Byte";
  }
  return "?";
}

std::map<std::string, StoredTensor> ReadPolicyTensors(const std::string& path) {
  return ReadArchiveTensors(path, ReadWholeFile(path));
}

bool AllFinite(const StoredTensor& t) {
  const std::size_t n = t.bytes.size() / static_cast<std::size_t>(ElementBytes(t.type));
  for (std::size_t i = 0; i < n; ++i) {
    if (t.type == StoredType::kFloat32) {
      float v;
      std::memcpy(&v, t.bytes.data() + 4 * i, 4);
      if (!std::isfinite(v)) return false;
    } else if (t.type == StoredType::kFloat64) {
      double v;
      std::memcpy(&v, t.bytes.data() + 8 * i, 8);
      if (!std::isfinite(v)) return false;
    }
  }
  return true;
}

bool AnyNegative(const StoredTensor& t) {
  const std::size_t n = t.bytes.size() / static_cast<std::size_t>(ElementBytes(t.type));
  for (std::size_t i = 0; i < n; ++i) {
    bool negative = false;
    if (t.type == StoredType::kFloat32) {
      float v;
      std::memcpy(&v, t.bytes.data() + 4 * i, 4);
      negative = v < 0;
    } else if (t.type == StoredType::kFloat64) {
      double v;
      std::memcpy(&v, t.bytes.data() + 8 * i, 8);
      negative = v < 0;
    } else if (t.type == StoredType::kInt64) {
      std::int64_t v;
      std::memcpy(&v, t.bytes.data() + 8 * i, 8);
      negative = v < 0;
    }
    if (negative) return true;
  }
  return false;
}

std::map<std::string, StoredTensor> ReadArchiveTensors(const std::string& path, const std::string& bytes) {
  const std::map<std::string, std::string> records = ReadZip(path, bytes);
  // LibTorch names the records <archive>/data.pkl and <archive>/data/<key>; the archive name is
  // the file's name at save time.
  const std::string* pickle = nullptr;
  std::string prefix;
  for (const auto& [name, bytes] : records) {
    const auto slash = name.find('/');
    if (slash != std::string::npos && name.compare(slash, std::string::npos, "/data.pkl") == 0) {
      if (pickle) throw io::ConfigError(path + ": data.pkl: more than one in the archive");
      pickle = &bytes;
      prefix = name.substr(0, slash + 1);
    }
  }
  if (!pickle) throw io::ConfigError(path + ": data.pkl: no such record (not a LibTorch archive)");
  if (pickle->size() > kMaxPickleBytes) {
    throw io::ConfigError(path + ": data.pkl: record of " + std::to_string(pickle->size()) +
                          " bytes exceeds 1 MiB");
  }
  Unpickler u(path, *pickle);
  std::map<std::string, std::size_t> found;
  u.Flatten(u.Run(), "", 0, &found);
  std::map<std::string, StoredTensor> out;
  std::uint64_t copied = 0;  // tensors may share a storage: bound the copies, not the records
  for (const auto& [name, k] : found) {
    auto fail = [&path, &tensor = name](const std::string& what) {
      throw io::ConfigError(path + ": " + tensor + ": " + what);
    };
    const Value& t = u.at(k);
    const Value& storage = u.at(t.v[0]);
    const std::vector<std::size_t>& sizes = u.at(t.v[1]).v;
    const std::vector<std::size_t>& strides = u.at(t.v[2]).v;
    const auto record = records.find(prefix + "data/" + storage.s);
    if (record == records.end()) fail("no storage record '" + storage.s + "'");
    const std::int64_t element = ElementBytes(storage.type);
    // The record holds the whole storage; the tensor must be a contiguous run inside it.
    if (std::uint64_t(storage.i) != record->second.size() / element ||
        record->second.size() % element != 0) {
      fail("storage of " + std::to_string(storage.i) + " elements in a record of " +
           std::to_string(record->second.size()) + " bytes");
    }
    if (sizes.size() != strides.size() || sizes.size() > 8) fail("sizes and strides of different or too many dimensions");
    StoredTensor st;
    st.type = storage.type;
    std::int64_t numel = 1;
    for (std::size_t d = 0; d < sizes.size(); ++d) {
      const std::int64_t s = u.at(sizes[d]).i;
      if (s < 0 || s > storage.i) fail("size " + std::to_string(s) + " outside its storage");
      st.sizes.push_back(s);
      numel = s == 0 ? 0 : (numel > storage.i / s ? storage.i + 1 : numel * s);
    }
    if (t.i < 0 || numel > storage.i || t.i > storage.i - numel) fail("elements outside its storage");
    copied += std::uint64_t(numel * element);
    if (copied > kMaxPolicyBytes) fail("tensors of more than 256 MiB in all");
    // Sizes and strides are at most the storage's numel (< 2^28 elements): no overflow.
    std::int64_t expected_stride = 1;
    for (std::size_t d = sizes.size(); d-- > 0;) {
      if (st.sizes[d] > 1 && u.at(strides[d]).i != expected_stride) fail("not a contiguous tensor");
      expected_stride = std::min(expected_stride * std::max<std::int64_t>(st.sizes[d], 1), storage.i + 1);
    }
    st.bytes = record->second.substr(static_cast<std::size_t>(t.i * element),
                                     static_cast<std::size_t>(numel * element));
    out.emplace(name, std::move(st));
  }
  return out;
}

}  // namespace vp::learning
