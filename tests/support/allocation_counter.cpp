#include "allocation_counter.hpp"

#include <atomic>
#include <cstdlib>
#include <new>

namespace {
std::atomic<int> g_counters{0};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counters.load(std::memory_order_relaxed) > 0) ++g_allocations;
  if (void* p = std::malloc(size ? size : 1)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace twin::testing {

CountAllocations::CountAllocations() {
  g_allocations = 0;
  ++g_counters;
}
CountAllocations::~CountAllocations() { --g_counters; }
long CountAllocations::count() const { return g_allocations.load(); }

}  // namespace twin::testing
