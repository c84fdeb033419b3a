#include "io/thermo_log.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "core/error.hpp"
#include "io/number_format.hpp"
#include "io/output_file.hpp"

namespace kdem {

std::string ThermoLog::format_value(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 9007199254740992.0)
    return format_int(static_cast<std::int64_t>(v));
  return format_double(v);
}

ThermoLog::ThermoLog(const std::string& dir, std::vector<std::string> columns, bool write_file)
    : path_(dir + "/thermo.csv"), columns_(std::move(columns)), write_file_(write_file) {
  open_ = true;
  if (!write_file_) return;
  const std::string tmp = temporary_name(path_);
  out_.open(tmp, std::ios::binary | std::ios::trunc);
  if (!out_) {
    open_ = false;
    throw InputError("cannot write " + tmp + ": " + std::strerror(errno));
  }
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (i) out_ << ',';
    out_ << columns_[i];
  }
  out_ << '\n';
  out_.flush();
}

ThermoLog::~ThermoLog() {
  // Not finished: keep the temporary file (what a crash would leave), never the final name.
  if (open_ && write_file_) out_.close();
}

void ThermoLog::write(const ThermoValues& row) {
  if (!open_) throw std::logic_error("ThermoLog::write after finish");
  if (row.size() != columns_.size())
    throw std::logic_error("ThermoLog: row has " + std::to_string(row.size()) + " values, header " +
                           std::to_string(columns_.size()));
  std::string line;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (row[i].first != columns_[i])
      throw std::logic_error("ThermoLog: column " + std::to_string(i) + " is '" + row[i].first +
                             "', header says '" + columns_[i] + "'");
    if (i) line += ',';
    line += format_value(row[i].second);
  }
  line += '\n';
  if (write_file_) {
    out_ << line;
    out_.flush();
    if (!out_) throw InputError("cannot write " + temporary_name(path_) + ": " + std::strerror(errno));
  }
  last_ = row;
  ++rows_;
}

void ThermoLog::finish() {
  if (!open_) return;
  open_ = false;
  if (!write_file_) return;
  out_.close();
  commit_temporary(path_);
}

void ThermoLog::abandon() {
  const bool was_open = open_;
  open_ = false;
  if (!write_file_) return;
  if (was_open) out_.close();
  std::remove(temporary_name(path_).c_str());
}

}  // namespace kdem
