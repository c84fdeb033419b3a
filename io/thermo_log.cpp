#include "io/thermo_log.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <sstream>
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

ThermoLog::ThermoLog(const std::string& dir, std::vector<std::string> columns, bool write_file, const std::string& file)
    : path_(dir + "/" + file), columns_(std::move(columns)), write_file_(write_file) {
  open_ = true;
  if (!write_file_) return;
  const std::string tmp = temporary_name(path_);
  out_.open(tmp, std::ios::binary | std::ios::trunc);
  if (!out_) {
    open_ = false;
    throw InputError("cannot write " + tmp + ": " + std::strerror(errno));
  }
  std::string header;
  for (std::size_t i = 0; i < columns_.size(); ++i) header += (i ? "," : "") + columns_[i];
  append(header + '\n');
}

ThermoLog::~ThermoLog() {
  // Not finished: keep the temporary file (what a crash would leave), never the final name.
  if (open_ && write_file_ && !write_file_failed_) out_.close();
}

void ThermoLog::write(const ThermoValues& row) {
  if (!open_) throw std::logic_error("ThermoLog::write after finish");
  if (row.size() != columns_.size())
    throw std::logic_error("ThermoLog: row has " + std::to_string(row.size()) + " values, header " +
                           std::to_string(columns_.size()));
  std::string line;
  for (std::size_t i = 0; i < row.size(); ++i) {
    if (row[i].first != columns_[i])
      throw std::logic_error("ThermoLog: column " + std::to_string(i) + " is '" + row[i].first + "', header says '" +
                             columns_[i] + "'");
    if (i) line += ',';
    line += format_value(row[i].second);
  }
  line += '\n';
  if (write_file_ && !write_file_failed_) append(line);
  last_ = row;
  ++rows_;
}

void ThermoLog::append(const std::string& text) {
  out_ << text;
  out_.flush();
  if (!out_) fail_write();
  complete_bytes_ += static_cast<std::streamoff>(text.size());
}

void ThermoLog::fail_write() {
  const int err = errno;
  const std::string tmp = temporary_name(path_);
  // Cut a partly written row off (shortening a file needs no space); the log stays open, so
  // that finish() still keeps the rows before it under the final name.
  out_.clear();
  out_.close();
  std::error_code ec;
  std::filesystem::resize_file(tmp, static_cast<std::uintmax_t>(complete_bytes_), ec);
  write_file_failed_ = true;
  throw InputError("cannot write " + tmp + ": " + write_error_text(err));
}

void ThermoLog::keep_rows(const std::vector<std::string>& lines) {
  if (rows_ > 0) throw std::logic_error("ThermoLog::keep_rows after write");
  std::string text;
  for (const auto& l : lines) text += l + '\n';
  if (write_file_ && !text.empty()) append(text);
  rows_ += static_cast<long>(lines.size());
}

bool ThermoLog::earlier_rows(const std::string& dir, const std::vector<std::string>& columns, long step,
                             std::vector<std::string>& rows, bool& has_step, const std::string& file) {
  rows.clear();
  has_step = false;
  const std::string final_path = dir + "/" + file, tmp = temporary_name(final_path);
  std::error_code ec;
  std::ifstream in(std::filesystem::exists(tmp, ec) ? tmp : final_path, std::ios::binary);
  std::string header;
  if (!in || !std::getline(in, header)) return false;
  std::string want;
  for (std::size_t i = 0; i < columns.size(); ++i) want += (i ? "," : "") + columns[i];
  const long step_col = static_cast<long>(std::find(columns.begin(), columns.end(), "step") - columns.begin());
  if (header != want || step_col == static_cast<long>(columns.size())) return false;
  std::string line;
  while (std::getline(in, line)) {
    if (in.eof()) break;  // no newline: a row cut off by a kill
    std::istringstream fields(line);
    std::string field;
    for (long c = 0; c <= step_col; ++c)
      if (!std::getline(fields, field, ',')) return false;
    char* end = nullptr;
    const long s = std::strtol(field.c_str(), &end, 10);
    if (field.empty() || *end != '\0') return false;
    if (s >= step) {
      has_step = s == step;
      break;
    }
    rows.push_back(line);
  }
  return true;
}

void ThermoLog::finish() {
  if (!open_) return;
  open_ = false;
  if (!write_file_) return;
  if (!write_file_failed_) out_.close();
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
