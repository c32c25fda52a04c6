// CsvTable: a CSV file with a header row, read with GDAL's CPL tokenizer.
//
// Accepts what published data sets write: quoted fields, spaces after commas, blank lines, CRLF.
// Columns are found by name, case-insensitively, with aliases ({"lon", "longitude"}); errors name
// the file, the line and the column.
#pragma once

#include <cstddef>
#include <string>
#include <vector>

namespace glvl {

class CsvTable {
 public:
  // Reads `path`. Throws std::runtime_error when it cannot be read and std::invalid_argument when
  // it has no header or a row has more fields than the header.
  static CsvTable Read(const std::string& path);

  const std::string& path() const { return path_; }
  const std::vector<std::string>& columns() const { return columns_; }
  std::size_t rows() const { return cells_.size(); }

  // Index of the first column matching one of `names` (case-insensitive), or -1.
  int FindColumn(const std::vector<std::string>& names) const;
  // As FindColumn(), but throws std::invalid_argument naming the file, the wanted column and the
  // columns it has.
  int Column(const std::vector<std::string>& names) const;

  // The cell at `row` (0-based, header excluded); empty for a short row.
  const std::string& Text(std::size_t row, int column) const;
  // The cell parsed as a finite number; throws naming file, line, column and text when it is not.
  double Number(std::size_t row, int column) const;
  // The 1-based line of `row` in the file, for messages.
  int Line(std::size_t row) const { return lines_[row]; }

 private:
  std::string path_;
  std::vector<std::string> columns_;
  std::vector<std::vector<std::string>> cells_;
  std::vector<int> lines_;
};

}  // namespace glvl
