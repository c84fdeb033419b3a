#pragma once
// Kokkos Tools counters for tests of what a step costs the host: allocations, deep copies and
// kernel launches (by label) seen while a Recorder is alive, and the sum of them over steps
// that did not rebuild the neighbour list. One Recorder at a time (the callbacks are global).
#include <Kokkos_Core.hpp>

#include <cstdint>
#include <map>
#include <string>

#include "core/simulation.hpp"

namespace kdem::test {

struct StepEvents {
  long allocations = 0;
  long deep_copies = 0;
  std::map<std::string, long> kernels;  // label -> launches
  long launches() const {
    long n = 0;
    for (const auto& kv : kernels) n += kv.second;
    return n;
  }
};

namespace step_events_detail {

inline StepEvents* g_events = nullptr;

inline void on_kernel(const char* name, const std::uint32_t, std::uint64_t* id) {
  if (g_events) ++g_events->kernels[name];
  *id = 0;
}
inline void on_allocate(const Kokkos::Tools::SpaceHandle, const char*, const void*, const std::uint64_t) {
  if (g_events) ++g_events->allocations;
}
inline void on_deep_copy(Kokkos::Tools::SpaceHandle, const char*, const void*, Kokkos::Tools::SpaceHandle, const char*,
                         const void*, std::uint64_t) {
  if (g_events) ++g_events->deep_copies;
}

}  // namespace step_events_detail

// Records what the Kokkos Tools interface reports while alive.
struct Recorder {
  explicit Recorder(StepEvents& e) {
    namespace T = Kokkos::Tools::Experimental;
    namespace D = step_events_detail;
    D::g_events = &e;
    T::set_begin_parallel_for_callback(D::on_kernel);
    T::set_begin_parallel_reduce_callback(D::on_kernel);
    T::set_begin_parallel_scan_callback(D::on_kernel);
    T::set_allocate_data_callback(D::on_allocate);
    T::set_begin_deep_copy_callback(D::on_deep_copy);
  }
  ~Recorder() {
    namespace T = Kokkos::Tools::Experimental;
    T::set_begin_parallel_for_callback(nullptr);
    T::set_begin_parallel_reduce_callback(nullptr);
    T::set_begin_parallel_scan_callback(nullptr);
    T::set_allocate_data_callback(nullptr);
    T::set_begin_deep_copy_callback(nullptr);
    step_events_detail::g_events = nullptr;
  }
};

// Steps `sim` (already past its first steps) one step at a time and returns the events of the
// first `wanted` steps that did not rebuild the neighbour list; requires that many such steps
// within 10 x wanted steps.
inline StepEvents quiet_step_events(Simulation& sim, int wanted, int* counted) {
  StepEvents total;
  *counted = 0;
  for (int tries = 0; tries < 10 * wanted && *counted < wanted; ++tries) {
    const long rebuilds = sim.rebuild_count();
    StepEvents e;
    {
      Recorder r(e);
      sim.step();
    }
    if (sim.rebuild_count() != rebuilds) continue;
    ++*counted;
    total.allocations += e.allocations;
    total.deep_copies += e.deep_copies;
    for (const auto& kv : e.kernels) total.kernels[kv.first] += kv.second;
  }
  return total;
}

}  // namespace kdem::test
