#pragma once

// Internal: vectors whose resize() leaves new elements uninitialised, for
// large arrays that are written in full right after (bucket lists, label
// blocks): value-initialising them first was a memset of tens of MB per run.

#include <memory>
#include <type_traits>
#include <vector>

namespace semform::implicit {

template <class T> struct UninitializedAllocator : std::allocator<T> {
  static_assert(std::is_trivially_default_constructible_v<T>);
  template <class U> struct rebind { using other = UninitializedAllocator<U>; };
  UninitializedAllocator() = default;
  template <class U> UninitializedAllocator(const UninitializedAllocator<U>&) noexcept {}
  template <class U> void construct(U* p) noexcept {
    ::new (static_cast<void*>(p)) U; // default-initialisation: no zeroing
  }
  template <class U, class... Args> void construct(U* p, Args&&... args) {
    ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
  }
};

/// A std::vector whose resize() does not zero the new elements.
template <class T> using UninitializedVector = std::vector<T, UninitializedAllocator<T>>;

} // namespace semform::implicit
