#pragma once
// Basic types shared by every kdem layer: precision, memory spaces, view aliases.
#include <Kokkos_Core.hpp>

#include <cstdint>

namespace kdem {

// Precision of all state and arithmetic. double by default; the whole library is written
// against this alias so that a float build stays a one-line change.
using real = double;

using ExecSpace = Kokkos::DefaultExecutionSpace;
using MemSpace = ExecSpace::memory_space;
using HostSpace = Kokkos::HostSpace;

using tag_t = std::int64_t;

using RealView = Kokkos::View<real*, MemSpace>;
using VecView = Kokkos::View<real* [3], MemSpace>;
using IntView = Kokkos::View<int*, MemSpace>;
using TagView = Kokkos::View<tag_t*, MemSpace>;

// Host copy type of a view (Kokkos 5 removed View::HostMirror; create_mirror_view's result
// type is the portable spelling).
template <class V>
using HostCopy = decltype(Kokkos::create_mirror_view(std::declval<V>()));

}  // namespace kdem
