#pragma once
// Counts heap allocations for no-allocation checks in tests: a replaced global operator new
// that counts only on the thread (and in the scope) that asks for it. Include it in exactly one
// source file of a test executable (it defines the global operators). Sanitizers bring their
// own operator new; under them nothing is replaced and RESPGATE_TEST_SANITIZED is defined.
#include <cstdlib>
#include <new>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define RESPGATE_TEST_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define RESPGATE_TEST_SANITIZED 1
#endif
#endif

namespace {
[[maybe_unused]] thread_local bool t_count_allocations = false;
[[maybe_unused]] thread_local long t_allocations = 0;
}  // namespace

#ifndef RESPGATE_TEST_SANITIZED
// GCC pairs the inlined free() with the operator new call site and warns; the pairing is
// right here (our new is malloc).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (t_count_allocations) ++t_allocations;
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t size) { return ::operator new(size); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop
#endif
