#pragma once
// Number formatting for kdem's text outputs (thermo.csv, summary.json, `kdem check`).
// Doubles are written in the shortest form that reads back to the same bits (at most 17
// significant digits), so two runs can be compared exactly from their text outputs.
#include <cstdint>
#include <string>

namespace kdem {

// Shortest round-trip text of a double ("0.1", "1e-05", "12"); "nan", "inf", "-inf" otherwise.
std::string format_double(double v);
std::string format_int(std::int64_t v);

// A number for terminal lines (progress, phase lines): an integral value below 1e5 in full
// ("30000"), else 3 significant digits ("0.043", "2.1e+05"); "nan", "inf" as printf says.
std::string format_short(double v);

// Human-readable byte count ("12.3 MiB") for terminal output only.
std::string format_bytes(double bytes);

}  // namespace kdem
