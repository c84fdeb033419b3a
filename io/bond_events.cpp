#include "io/bond_events.hpp"

#include <cstdio>
#include <fstream>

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

}  // namespace kdem
