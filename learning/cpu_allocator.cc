#include "learning/cpu_allocator.h"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>

#include <array>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

namespace vp::learning {
namespace {

// Blocks carry a header of one alignment unit (LibTorch aligns CPU tensors to 64 bytes) with
// their owner and size class, so the deleter needs only the block.
constexpr std::size_t kAlignment = 64;
// Size classes: 4 per doubling from 256 bytes (at most 20 % of a block unused) to 56 MB;
// larger blocks go straight back to malloc.
constexpr std::size_t kSmallest = 256;
constexpr int kClassesPerDoubling = 4;
constexpr int kClasses = 18 * kClassesPerDoubling;
// At most this many bytes wait in one thread's cache; past it a freed block is given back.
constexpr std::size_t kMaxCachedBytes = std::size_t(512) << 20;

}  // namespace

namespace detail {

std::size_t SizeClassBytes(int c) {
  const std::size_t base = kSmallest << (c / kClassesPerDoubling);
  return base + base / kClassesPerDoubling * (c % kClassesPerDoubling);
}

int SizeClass(std::size_t n) {
  if (n <= kSmallest) return 0;
  const int octave = (63 - __builtin_clzll(n - 1)) - 8;  // kSmallest << octave <= n - 1
  const std::size_t base = kSmallest << octave, step = base / kClassesPerDoubling;
  const int c = octave * kClassesPerDoubling + static_cast<int>((n - base + step - 1) / step);
  return c < kClasses ? c : -1;
}

}  // namespace detail

namespace {

using detail::SizeClass;
using detail::SizeClassBytes;

// Each thread keeps its own blocks: a block freed on another thread goes back to the cache of
// the thread that took it (training's gradients are taken on the shard threads and freed on
// the caller), so each thread's cache holds what that thread asks for. The lock is the owner's
// and almost never contended. A cache lives as long as the process: tensors may be freed
// during static destruction, or after their thread ended.
struct ThreadCache {
  std::mutex mutex;
  std::array<std::vector<void*>, kClasses> free;
  std::size_t bytes = 0;
};

struct Header {
  ThreadCache* owner;  // null: not cached (too large)
  int size_class;
};
static_assert(sizeof(Header) <= kAlignment);

ThreadCache& OwnCache() {
  thread_local ThreadCache* cache = new ThreadCache;
  return *cache;
}

std::size_t RoundUp(std::size_t n) { return (n + kAlignment - 1) / kAlignment * kAlignment; }

void Free(void* block) {
  if (!block) return;
  const Header& h = *static_cast<Header*>(block);
  if (h.owner) {
    std::lock_guard<std::mutex> lock(h.owner->mutex);
    if (h.owner->bytes + SizeClassBytes(h.size_class) <= kMaxCachedBytes) {
      h.owner->free[h.size_class].push_back(block);
      h.owner->bytes += SizeClassBytes(h.size_class);
      return;
    }
  }
  std::free(block);
}

class CachingCpuAllocator final : public c10::Allocator {
 public:
  c10::DataPtr allocate(std::size_t n) const override {
    if (n == 0) return {nullptr, nullptr, &Free, c10::Device(c10::DeviceType::CPU)};
    const int c = SizeClass(n);
    void* block = nullptr;
    if (c >= 0) {
      ThreadCache& cache = OwnCache();
      std::lock_guard<std::mutex> lock(cache.mutex);
      std::vector<void*>& list = cache.free[c];
      if (!list.empty()) {
        block = list.back();  // the most recently freed: the likeliest still in cache
        list.pop_back();
        cache.bytes -= SizeClassBytes(c);
      }
    }
    if (!block) {
      block = std::aligned_alloc(kAlignment, kAlignment + (c >= 0 ? SizeClassBytes(c) : RoundUp(n)));
      if (!block) throw std::bad_alloc();
      *static_cast<Header*>(block) = {c >= 0 ? &OwnCache() : nullptr, c};
    }
    return {static_cast<char*>(block) + kAlignment, block, &Free, c10::Device(c10::DeviceType::CPU)};
  }
};

}  // namespace

bool UseCachingCpuAllocator() {
#if defined(__SANITIZE_ADDRESS__)
  return false;  // AddressSanitizer is to see each tensor's own allocation
#else
  static const bool installed = [] {
    // Never destroyed: tensors may be freed during static destruction.
    c10::SetCPUAllocator(new CachingCpuAllocator, /*priority=*/1);
    return true;
  }();
  return installed;
#endif
}

}  // namespace vp::learning
