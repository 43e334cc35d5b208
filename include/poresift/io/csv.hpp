#pragma once
// CSV output for tables. Files are written whole or not at all: into a temporary file beside the
// target, renamed over it once complete, so that an interrupted run never leaves half a file.
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "poresift/study/table.hpp"

namespace poresift::io {

// Writes `table` with a header line of column names, preceded by `comments` as "# ..." lines.
// Numbers are printed with 17 significant digits so that they read back bit for bit; non-finite
// cells are left empty. Throws std::runtime_error naming the file on failure.
void write_csv(const std::filesystem::path& path, const study::Table& table,
               const std::vector<std::string>& comments = {});

// Reads a table as write_csv writes it: "#" comment lines, a header of column names, rows of
// numbers (an empty cell reads as NaN). Throws InputError with the file and line for a row of
// another width or a cell that is not a number.
study::Table read_csv(const std::filesystem::path& path);

// A table whose rows may start with a text label (a case's name) and whose numeric columns each
// have their own fmt spec (".6g", ".9g", ".0f": as many digits as the quantity is worth), as the
// report's figure tables are. Written atomically, like write_csv.
struct LabelledTable {
  std::string comment;                    // one "# " line
  std::vector<std::string> columns;       // every column's name, the label column's first when there are labels
  std::vector<std::string> labels;        // one per row, or empty: no label column
  std::vector<std::vector<double>> rows;  // the numeric cells
  std::vector<std::string> formats;       // one fmt spec per numeric column, without braces
};
void write_labelled_csv(const std::filesystem::path& path, const LabelledTable& table);

// Writes `contents` to `path` atomically (temporary file, then rename).
void write_file_atomically(const std::filesystem::path& path, const std::string& contents);

// One line of cells as write_csv writes them (17 significant digits, non-finite cells empty),
// with its newline; and a header line of column names.
std::string csv_row(const std::vector<double>& cells);
std::string csv_header(const std::vector<std::string>& columns);

// A CSV file written a row at a time, for a long run's series that can be watched while it grows
// (so not atomic): a new file gets the comments and the header; `append` onto an existing file
// continues it (a resumed run's rows after those of the run it resumes). Throws
// std::runtime_error naming the file when it cannot be opened.
class CsvAppender {
 public:
  CsvAppender(const std::filesystem::path& path, const std::vector<std::string>& columns,
              const std::vector<std::string>& comments, bool append);
  void write(const std::vector<double>& cells) { out_ << csv_row(cells); }
  void close() { out_.close(); }

 private:
  std::ofstream out_;
};

}  // namespace poresift::io
