// Counts heap allocations, for tests of code that must not allocate (the 4 ms
// path). Every test binary links the replacement operator new behind it.
#pragma once

namespace twin::testing {

// Counts the allocations made while it is alive (on any thread).
class CountAllocations {
 public:
  CountAllocations();
  ~CountAllocations();
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  long count() const;
};

}  // namespace twin::testing
