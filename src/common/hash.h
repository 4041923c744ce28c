// FNV-1a 64: a stable hash of bytes (store identities, terrain hashes); splitmix64's mixer for seeds.
// Both the same on every platform.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace travsim {

inline constexpr std::uint64_t kFnvOffset = 1469598103934665603ULL;

inline std::uint64_t fnv1a(const void* data, std::size_t n, std::uint64_t h = kFnvOffset) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ULL;
  return h;
}

inline std::uint64_t fnv1a(const std::string& s, std::uint64_t h = kFnvOffset) { return fnv1a(s.data(), s.size(), h); }

/// splitmix64's output function: a well-mixed 64-bit value from any input (seeds of trials, splits,
/// frames), the same on every platform.
inline std::uint64_t mix64(std::uint64_t z) {
  z += 0x9e3779b97f4a7c15ULL;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

}  // namespace travsim
