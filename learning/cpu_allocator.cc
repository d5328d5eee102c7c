#include "learning/cpu_allocator.h"

#include <c10/core/Allocator.h>
#include <c10/core/CPUAllocator.h>
#include <c10/core/alignment.h>
#include <c10/util/Exception.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <mutex>
#include <new>
#include <vector>

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) || __has_feature(thread_sanitizer)
#define VP_SANITIZED_ALLOCATIONS 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define VP_SANITIZED_ALLOCATIONS 1
#endif

namespace vp::learning {
namespace {

// Each block starts with a header of one alignment unit (its owner and size class); the
// tensor's data follows, so data and context are the same pointer (what c10's raw_allocate,
// used by oneDNN's scratch buffers, requires).
constexpr std::size_t kAlignment = 64;
static_assert(kAlignment >= c10::gAlignment, "LibTorch's CPU alignment");
// Size classes: 4 per doubling from 256 bytes (at most 20 % of a block unused) to 56 MB;
// larger blocks go straight back to malloc.
constexpr std::size_t kSmallest = 256;
constexpr int kClassesPerDoubling = 4;
// At most this many bytes wait in one thread's cache; past it a freed block is given back.
// Classes are not merged, so a cache can hold each class's peak at once.
constexpr std::size_t kMaxCachedBytes = std::size_t(256) << 20;

}  // namespace

namespace detail {

std::size_t SizeClassBytes(int c) {
  const std::size_t base = kSmallest << (c / kClassesPerDoubling);
  return base + base / kClassesPerDoubling * (c % kClassesPerDoubling);
}

int SizeClass(std::size_t n) {
  if (n <= kSmallest) return 0;
  const int octave = (63 - __builtin_clzll(n - 1)) - 8;  // kSmallest << octave <= n - 1
  if (octave >= kSizeClasses / kClassesPerDoubling) return -1;
  const std::size_t base = kSmallest << octave, step = base / kClassesPerDoubling;
  const int c = octave * kClassesPerDoubling + static_cast<int>((n - base + step - 1) / step);
  return c < kSizeClasses ? c : -1;
}

}  // namespace detail

namespace {

using detail::kSizeClasses;
using detail::SizeClass;
using detail::SizeClassBytes;

// Each thread keeps its own blocks: a block freed on another thread goes back to the cache of
// the thread that took it (training's gradients are taken on the shard threads and freed on
// the caller), so each thread's cache holds what that thread asks for. The lock is the owner's
// and almost never contended. When a thread ends, its cache gives its blocks back and takes no
// more; the cache object itself stays (a few kB), since blocks it handed out may be freed
// later, even during static destruction.
struct ThreadCache {
  std::mutex mutex;
  bool alive = true;
  std::array<std::vector<void*>, kSizeClasses> free;
  std::size_t bytes = 0;
};

struct Header {
  ThreadCache* owner;  // null: not cached (too large)
  int size_class;
};
static_assert(sizeof(Header) <= kAlignment, "the header fits its unit");

struct ThreadCacheHolder {
  ThreadCache* cache = new ThreadCache;
  ~ThreadCacheHolder() {
    std::lock_guard<std::mutex> lock(cache->mutex);
    cache->alive = false;
    for (std::vector<void*>& list : cache->free) {
      for (void* block : list) std::free(block);
      list.clear();
    }
    cache->bytes = 0;
  }
};

ThreadCache& OwnCache() {
  thread_local ThreadCacheHolder holder;
  return *holder.cache;
}

void FreeData(void* data) {
  if (!data) return;
  void* block = static_cast<char*>(data) - kAlignment;
  const Header& h = *static_cast<Header*>(block);
  if (h.owner) {
    std::lock_guard<std::mutex> lock(h.owner->mutex);
    if (h.owner->alive && h.owner->bytes + SizeClassBytes(h.size_class) <= kMaxCachedBytes) {
      try {
        h.owner->free[h.size_class].push_back(block);
        h.owner->bytes += SizeClassBytes(h.size_class);
        return;
      } catch (const std::bad_alloc&) {
        // No room to keep it: give it back below (a deleter must not throw).
      }
    }
  }
  std::free(block);
}

class CachingCpuAllocator final : public c10::Allocator {
 public:
  c10::DataPtr allocate(std::size_t n) const override {
    if (n == 0) return {nullptr, nullptr, &FreeData, c10::Device(c10::DeviceType::CPU)};
    TORCH_CHECK_WITH(OutOfMemoryError, n <= static_cast<std::size_t>(PTRDIFF_MAX) - 2 * kAlignment,
                     "CPU tensor of ", n, " bytes: too large to allocate");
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
      const std::size_t bytes = c >= 0 ? SizeClassBytes(c) : (n + kAlignment - 1) / kAlignment * kAlignment;
      block = std::aligned_alloc(kAlignment, kAlignment + bytes);
      TORCH_CHECK_WITH(OutOfMemoryError, block, "CPU tensor of ", n, " bytes: out of memory");
      *static_cast<Header*>(block) = {c >= 0 ? &OwnCache() : nullptr, c};
    }
    void* data = static_cast<char*>(block) + kAlignment;
    return {data, data, &FreeData, c10::Device(c10::DeviceType::CPU)};
  }

  c10::DeleterFnPtr raw_deleter() const override { return &FreeData; }
};

}  // namespace

bool UseCachingCpuAllocator() {
#if defined(VP_SANITIZED_ALLOCATIONS)
  return false;  // a sanitizer is to see each tensor's own allocation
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
