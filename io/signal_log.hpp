#pragma once
// DIR/signals.csv ([output] receivers, docs/output.md "signals.csv"): the receivers' signals
// (boundary/receivers.hpp), a header row then a row at every step that is a multiple of
// [output] receivers_every (step 0 included), numbers as in thermo.csv (shortest exact form).
// The file goes through the same life cycle as thermo.csv (io/thermo_log.hpp): rows to
// signals.csv.tmp, renamed by finish(); a restart from a checkpoint of the output folder keeps
// the rows before its step, so the file ends as an uninterrupted run leaves it. Rank 0 writes;
// every rank takes part in the rows (collective reductions).
#include <memory>
#include <string>

#include "boundary/receivers.hpp"
#include "io/run_outputs.hpp"
#include "io/scene.hpp"
#include "io/thermo_log.hpp"

namespace kdem {

class SignalLog {
 public:
  // Null when the scene declares no receivers; InputError for a receiver that is no group.
  // Before the run starts (it registers the receivers' per-grain reference, which checkpoints
  // hold).
  static std::unique_ptr<SignalLog> make(const Scene& scene, Simulation& sim);
  SignalLog(const Scene& scene, Simulation& sim);
  // Rank 0, where thermo.csv's earlier rows are read: the rows a restart into the folder of the
  // run it continues keeps (those before its step), then DIR/signals.csv is removed (a failed
  // run leaves no file of an earlier one).
  void prepare(const RunStart& start, const std::string& dir);
  // After the run's start (setup, or a restart: restarted): takes the reference (a fresh run),
  // opens the file (rank 0, with the rows prepare kept) and writes the start step's row when it
  // is due. Collective.
  void start(Simulation& sim, const std::string& dir, bool restarted);
  // After a step (after the checkpoint of that step): the row when due. Collective.
  void after_step(const Simulation& sim);
  void finish();   // rename to signals.csv
  void abandon();  // delete the temporary file (the run never started)

 private:
  Receivers receivers_;
  long every_ = 1;
  std::unique_ptr<ThermoLog> log_;
  std::vector<std::string> earlier_rows_;
};

}  // namespace kdem
