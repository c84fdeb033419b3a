#pragma once
// A small, format-free interface through which stages (and other run state such as the phase
// runner) save and restore what a checkpoint must hold beyond the grains and the pair states:
// named arrays of doubles / 64-bit integers and scalar attributes. io/checkpoint implements it
// with HDF5 (one HDF5 group per stage); core knows nothing about the file format.
//
// Contract (docs/output.md, "Checkpoints"):
//  - Stage state is REPLICATED: every rank holds the same values (walls, servo integrators,
//    phase counters). The checkpoint stores rank 0's copy; on restart every rank reads it.
//    Per-grain state belongs in Particles::aux columns, per-pair state in a PairState returned
//    by Stage::pair_states(): both are saved and distributed over ranks by the checkpoint code.
//  - save_state runs at a checkpoint step, after Simulation::rebuild_now(); load_state runs on
//    restart after Simulation::setup(false) (so on_rebuild has run and aux columns exist) and
//    must overwrite everything setup initialised (e.g. a reference volume taken at first setup).
//  - Names are plain identifiers ([A-Za-z0-9_]); a reader asked for a missing name throws
//    kdem::InputError naming it (a checkpoint from an incompatible version or scene).
#include <cstdint>
#include <string>
#include <vector>

namespace kdem {

class StateWriter {
 public:
  virtual ~StateWriter() = default;
  virtual void write(const std::string& name, const std::vector<double>& values) = 0;
  virtual void write(const std::string& name, const std::vector<std::int64_t>& values) = 0;
  virtual void attribute(const std::string& name, double value) = 0;
  virtual void attribute(const std::string& name, std::int64_t value) = 0;
  virtual void attribute(const std::string& name, const std::string& value) = 0;
};

class StateReader {
 public:
  virtual ~StateReader() = default;
  virtual bool has(const std::string& name) const = 0;  // an array or an attribute
  virtual std::vector<double> read_doubles(const std::string& name) const = 0;
  virtual std::vector<std::int64_t> read_ints(const std::string& name) const = 0;
  virtual double attribute_double(const std::string& name) const = 0;
  virtual std::int64_t attribute_int(const std::string& name) const = 0;
  virtual std::string attribute_string(const std::string& name) const = 0;
};

// Anything with checkpointed state of its own (stages, the phase runner).
class Checkpointable {
 public:
  virtual ~Checkpointable() = default;
  virtual void save_state(StateWriter&) const {}
  virtual void load_state(StateReader&) {}
};

}  // namespace kdem
