#pragma once
// Limits on what an input may make kdem read or allocate, checked before the work is done, so
// that a bad path or a crafted file is an InputError (exit 2) with a message, never a crash:
//  - a path that is a directory is named as one (not "empty file" or "section missing");
//  - a text input (the scene) is read up to a size limit (a device like /dev/zero never ends);
//  - an allocation an input asks for (rows of a dataset, grains of a checkpoint or scene) is
//    compared with the memory this process may still use.
#include <cstdint>
#include <string>

namespace kdem {

// InputError "<path>: <what> is a directory, not a file" when path names a directory.
void refuse_directory(const std::string& path, const std::string& what);

// The whole of a text file, at most max_bytes (InputError naming the file and the limit above it,
// or when it cannot be opened).
std::string read_text_file(const std::string& path, const std::string& what, std::int64_t max_bytes);

// Bytes this process may still allocate: the smallest of the system's available memory
// (/proc/meminfo MemAvailable), the address-space limit (RLIMIT_AS) less what is mapped now,
// and the cgroup's memory.max less memory.current. A large value when none is known.
std::int64_t available_memory_bytes();

// InputError "<what> needs about N of memory, only M is available" when bytes exceeds
// available_memory_bytes().
void check_memory(double bytes, const std::string& what);

// Memory models for the checks before grains are made or loaded: the host grain set (ten
// doubles, material and tag per grain) and a lower bound of the simulation state after setup
// (grain fields, ghosts, neighbour list and pair states: `kdem check` measures 250-550 bytes
// per grain on dense and dilute scenes).
constexpr double grain_set_bytes_per_grain = 10 * 8 + 4 + 8;
constexpr double state_bytes_per_grain = 250;

}  // namespace kdem
