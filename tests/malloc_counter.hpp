// A malloc-counting guard for real-time-safety tests: counts calls of the global operator new
// (every allocation of the standard library goes through it) between construction and
// `allocations()`. Not available under sanitizers, which replace the allocator themselves.
#pragma once

namespace hyservo::test {

bool allocation_counting_available() noexcept;

class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  long allocations() const noexcept;

 private:
  long start_;
};

}  // namespace hyservo::test
