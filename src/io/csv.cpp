#include "poresift/io/csv.hpp"

#include <cmath>
#include <fstream>
#include <stdexcept>

#include <fmt/format.h>

#include "poresift/io/input_error.hpp"

namespace poresift::io {

void write_labelled_csv(const std::filesystem::path& path, const LabelledTable& table) {
  std::string out = "# " + table.comment + "\n";
  for (std::size_t c = 0; c < table.columns.size(); ++c) out += (c > 0 ? "," : "") + table.columns[c];
  out += "\n";
  for (std::size_t r = 0; r < table.rows.size(); ++r) {
    const bool labelled = !table.labels.empty();
    if (labelled) out += table.labels[r];
    for (std::size_t c = 0; c < table.rows[r].size(); ++c) {
      if (labelled || c > 0) out += ",";
      out += fmt::format(fmt::runtime("{:" + table.formats.at(c) + "}"), table.rows[r][c]);
    }
    out += "\n";
  }
  write_file_atomically(path, out);
}

study::Table read_csv(const std::filesystem::path& path) {
  const detail::FileText file(path);
  detail::LineCursor cursor(file.text());
  study::Table table;
  std::vector<std::string_view> fields;
  bool header = true;
  for (std::string_view line; cursor.next(line);) {
    const std::string_view text = detail::trim(line);
    if (text.empty() || text.front() == '#') continue;
    detail::split_commas(text, fields);
    if (header) {
      for (const auto f : fields) table.columns.emplace_back(f);
      header = false;
      continue;
    }
    if (fields.size() != table.columns.size())
      throw InputError(path, cursor.line_number(),
                       fmt::format("{} cells, the header has {} columns", fields.size(), table.columns.size()));
    std::vector<double> row(fields.size());
    for (std::size_t k = 0; k < fields.size(); ++k)
      row[k] = fields[k].empty() ? std::nan("")
                                 : detail::parse_finite(fields[k], table.columns[k], path, cursor.line_number());
    table.rows.push_back(std::move(row));
  }
  if (header) throw InputError(path, 0, "no header line of column names");
  return table;
}

void write_file_atomically(const std::filesystem::path& path, const std::string& contents) {
  const std::filesystem::path tmp = path.string() + ".partial";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(fmt::format("cannot write {}", path.string()));
    out << contents;
    out.flush();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw std::runtime_error(fmt::format("failed while writing {}", path.string()));
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error(fmt::format("cannot move {} into place: {}", path.string(), ec.message()));
  }
}

std::string csv_row(const std::vector<double>& cells) {
  std::string text;
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i) text += ',';
    if (std::isfinite(cells[i])) text += fmt::format("{:.17g}", cells[i]);
  }
  text += '\n';
  return text;
}

std::string csv_header(const std::vector<std::string>& columns) {
  std::string text;
  for (std::size_t i = 0; i < columns.size(); ++i) text += (i ? "," : "") + columns[i];
  return text + '\n';
}

void write_csv(const std::filesystem::path& path, const study::Table& table, const std::vector<std::string>& comments) {
  std::string text;
  for (const auto& c : comments) text += fmt::format("# {}\n", c);
  text += csv_header(table.columns);
  for (const auto& row : table.rows) text += csv_row(row);
  write_file_atomically(path, text);
}

CsvAppender::CsvAppender(const std::filesystem::path& path, const std::vector<std::string>& columns,
                         const std::vector<std::string>& comments, bool append)
    : out_(path, append ? std::ios::app : std::ios::trunc) {
  if (!out_) throw std::runtime_error(fmt::format("cannot write '{}'", path.string()));
  if (append) return;
  for (const auto& c : comments) out_ << fmt::format("# {}\n", c);
  out_ << csv_header(columns);
}

}  // namespace poresift::io
