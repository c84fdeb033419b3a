#pragma once
// Output files are written under a temporary name and renamed when complete (SCENES.md), so
// a file with the final name is always whole. A crash leaves at most a "NAME.tmp".
#include <string>

namespace kdem {

// The temporary name used while `path` is being written.
std::string temporary_name(const std::string& path);

// Write `content` to temporary_name(path), flush, then rename onto `path`.
// Throws InputError (the output location is user input) when the file cannot be written.
void write_file_atomic(const std::string& path, const std::string& content);

// Rename temporary_name(path) onto path. Throws InputError on failure.
void commit_temporary(const std::string& path);

// Create the output directory (and parents). Throws InputError naming it on failure.
void make_output_dir(const std::string& dir);

}  // namespace kdem
