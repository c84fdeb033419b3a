#include "io/signal_log.hpp"

#include <cstdio>

#include "core/simulation.hpp"

namespace kdem {

namespace {
const char* const signals_file = "signals.csv";
}

std::unique_ptr<SignalLog> SignalLog::make(const Scene& scene, Simulation& sim) {
  if (scene.output.receivers.empty()) return nullptr;
  return std::make_unique<SignalLog>(scene, sim);
}

SignalLog::SignalLog(const Scene& scene, Simulation& sim)
    : receivers_(sim, scene.output.receivers, scene.output.receivers_where), every_(scene.output.receivers_every) {}

void SignalLog::prepare(const RunStart& start, const std::string& dir) {
  earlier_rows_ = continued_thermo(start, dir, receivers_.columns(), signals_file).rows;
  std::remove((dir + "/" + signals_file).c_str());
}

void SignalLog::start(Simulation& sim, const std::string& dir, bool restarted) {
  if (!restarted) receivers_.take_reference(sim);
  const std::vector<std::string> columns = receivers_.columns();
  if (sim.comm().is_root()) {
    log_ = std::make_unique<ThermoLog>(dir, columns, true, signals_file);
    log_->keep_rows(earlier_rows_);
    earlier_rows_.clear();
  } else {
    log_ = std::make_unique<ThermoLog>(dir, columns, false, signals_file);
  }
  after_step(sim);
}

void SignalLog::after_step(const Simulation& sim) {
  if (sim.current_step() % every_ != 0) return;
  log_->write(receivers_.row(sim));
}

void SignalLog::finish() {
  if (log_) log_->finish();
}

void SignalLog::abandon() {
  if (log_) log_->abandon();
}

}  // namespace kdem
