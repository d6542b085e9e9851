// Test helper for the no-allocation tests: replaces every form of the global operator new and
// delete with malloc / free and counts the allocations. Include it in exactly one source file
// of a test binary (the replacements are that binary's); read the count with
// surgym::testing::allocations().
#pragma once

#include <atomic>
#include <cstdlib>
#include <new>

namespace surgym::testing {

inline std::atomic<long>& allocation_counter() {
  static std::atomic<long> count{0};
  return count;
}
// Allocations through operator new so far in this binary.
inline long allocations() { return allocation_counter().load(std::memory_order_relaxed); }

inline void* counted_malloc(std::size_t size) {
  allocation_counter().fetch_add(1, std::memory_order_relaxed);
  return std::malloc(size ? size : 1);
}

}  // namespace surgym::testing

// The replaced new/delete pair is malloc/free; GCC's inlining-based check cannot see that the
// two replacements match and warns about every delete.
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"

// Every form is replaced, so that all of them pair malloc with free (a library calling the
// nothrow or array forms would otherwise mix allocators).
void* operator new(std::size_t size) {
  if (void* p = surgym::testing::counted_malloc(size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return operator new(size); }
void* operator new(std::size_t size, const std::nothrow_t&) noexcept {
  return surgym::testing::counted_malloc(size);
}
void* operator new[](std::size_t size, const std::nothrow_t&) noexcept {
  return surgym::testing::counted_malloc(size);
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, const std::nothrow_t&) noexcept { std::free(p); }
void operator delete[](void* p, const std::nothrow_t&) noexcept { std::free(p); }
