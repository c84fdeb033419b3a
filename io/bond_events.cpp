#include "io/bond_events.hpp"

#include <cstdio>
#include <fstream>

#include "contact/bond_book.hpp"
#include "contact/bond_stage.hpp"
#include "core/error.hpp"
#include "core/simulation.hpp"
#include "io/number_format.hpp"
#include "io/output_file.hpp"

namespace kdem {

namespace {

class BondEventFile {
 public:
  explicit BondEventFile(std::string path) : path_(std::move(path)) {}
  ~BondEventFile() {
    if (!out_.is_open()) return;
    out_.close();
    try {
      commit_temporary(path_);
    } catch (...) {
      // A destructor must not throw; the rows stay in the .tmp file.
    }
  }
  void write(const std::vector<BondEvent>& events) {
    if (!out_.is_open()) {
      std::remove(path_.c_str());  // a previous run's events must not pass for this run's
      out_.open(temporary_name(path_), std::ios::trunc);
      if (!out_) throw InputError(path_ + ": cannot write the bond events file");
      out_ << "step,time,tag_i,tag_j,mode,sigma_max,tau_max\n";
    }
    for (const BondEvent& e : events)
      out_ << format_int(e.step) << ',' << format_double(e.time) << ',' << format_int(e.tag_i) << ','
           << format_int(e.tag_j) << ',' << bond_mode_name(e.mode) << ',' << format_double(e.sigma_max) << ','
           << format_double(e.tau_max) << '\n';
    out_.flush();
  }

 private:
  std::string path_;
  std::ofstream out_;
};

}  // namespace

void attach_bond_event_log(Simulation& sim, const std::string& dir) {
  auto* bonds = sim.find_stage<BondedStage>();
  if (!bonds) return;
  auto file = std::make_shared<BondEventFile>(dir + "/bond_events.csv");
  bonds->set_event_sink([file](const std::vector<BondEvent>& events) { file->write(events); });
}

std::vector<std::int32_t> intact_bonds_per_grain(const Simulation& sim) {
  const Particles& p = sim.particles();
  std::vector<std::int32_t> count(static_cast<std::size_t>(p.n_local), 0);
  const BondBook* book = sim.find_stage<BondBook>();
  if (!book) return count;
  const NeighborList& list = sim.neighbors();
  const PairState& bonds = book->bond_state();
  if (bonds.entries() != list.n_pairs || list.n_pairs == 0) return count;  // not keyed to the list
  const auto pairs = std::make_pair(0, list.n_pairs);
  auto rows = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(list.pair_row, pairs));
  auto nbrs = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(list.neighbors, pairs));
  // (whole rows: a contiguous copy on every backend)
  auto st = Kokkos::create_mirror_view_and_copy(HostSpace(), Kokkos::subview(bonds.values, pairs, Kokkos::ALL));
  // Both grains owned: one entry for the pair. One a ghost: the owned grain's entry here, and
  // the ghost's owner (another rank, or this one across a periodic boundary) has its mirror.
  for (int k = 0; k < list.n_pairs; ++k) {
    if (st(k, ParallelBond::intact) == real(0)) continue;
    ++count[static_cast<std::size_t>(rows(k))];
    if (nbrs(k) < p.n_local) ++count[static_cast<std::size_t>(nbrs(k))];
  }
  return count;
}

}  // namespace kdem
