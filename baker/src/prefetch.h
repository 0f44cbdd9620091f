#pragma once
// A prefetch hint for the baker's loops whose reads are random (gathers through an index).
// Internal: not installed. Always inlined: GCC may delete a call to a function whose only
// effect is a prefetch.

namespace fas {

#if defined(__GNUC__) || defined(__clang__)
__attribute__((always_inline)) inline void prefetch(const void* address) { __builtin_prefetch(address); }
#else
inline void prefetch(const void*) {}
#endif

}  // namespace fas
