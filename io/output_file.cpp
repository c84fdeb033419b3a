#include "io/output_file.hpp"

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "core/error.hpp"

namespace kdem {

std::string temporary_name(const std::string& path) { return path + ".tmp"; }

void write_file_atomic(const std::string& path, const std::string& content) {
  const std::string tmp = temporary_name(path);
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw InputError("cannot write " + tmp + ": " + std::strerror(errno));
    out << content;
    out.flush();
    if (!out) throw InputError("cannot write " + tmp + ": " + std::strerror(errno));
  }
  commit_temporary(path);
}

void commit_temporary(const std::string& path) {
  const std::string tmp = temporary_name(path);
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw InputError("cannot rename " + tmp + " to " + path + ": " + std::strerror(errno));
}

void make_output_dir(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw InputError("cannot create output directory " + dir + ": " + ec.message());
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError("output path " + dir + " exists and is not a directory");
}

}  // namespace kdem
