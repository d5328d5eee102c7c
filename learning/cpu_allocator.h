#pragma once
/// A caching allocator for LibTorch's CPU tensors (internal to learning/; includes no torch
/// header). Training frees and allocates again the same activation and gradient buffers every
/// minibatch, hundreds of them of 1 kB-2 MB: in a profile of NNO's PPO training, glibc's
/// malloc and free took about 5 % of the CPU samples (splitting and merging blocks, page
/// faults). Freed blocks are kept here by size class, per thread, and handed out again. No
/// value depends on it: a tensor's memory is written before it is read.

#include <cstddef>

namespace vp::learning {

/// Makes the caching allocator LibTorch's CPU allocator for the rest of the process (once;
/// later calls do nothing). Tensors allocated before keep their own deleter. The trainer calls
/// it as it starts, before its threads: c10 allows the switch only while no other thread
/// allocates. Not in a build with a sanitizer, which is to see every allocation: returns
/// whether it is in use.
bool UseCachingCpuAllocator();

namespace detail {
constexpr int kSizeClasses = 72;  ///< 256 bytes to 56 MB
/// The size class of a block of n bytes (-1: too large to cache), and its usable bytes.
int SizeClass(std::size_t n);
std::size_t SizeClassBytes(int size_class);
}  // namespace detail

}  // namespace vp::learning
