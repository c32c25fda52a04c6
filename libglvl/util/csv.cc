#include "libglvl/util/csv.h"

#include <cpl_string.h>

#include <fstream>

#include "libglvl/util/check.h"
#include "libglvl/util/strings.h"

namespace glvl {
namespace {

std::vector<std::string> Tokenize(const std::string& line) {
  const int flags =
      CSLT_HONOURSTRINGS | CSLT_ALLOWEMPTYTOKENS | CSLT_STRIPLEADSPACES | CSLT_STRIPENDSPACES;
  char** tokens = CSLTokenizeString2(line.c_str(), ",", flags);
  std::vector<std::string> fields;
  for (int i = 0; tokens != nullptr && tokens[i] != nullptr; ++i) fields.push_back(tokens[i]);
  CSLDestroy(tokens);
  return fields;
}

}  // namespace

CsvTable CsvTable::Read(const std::string& path) {
  std::ifstream file(path);
  GLVL_CHECK_IO(file.good(), "cannot open CSV file '" << path << "'");
  CsvTable table;
  table.path_ = path;
  std::string line;
  int line_number = 0;
  while (std::getline(file, line)) {
    ++line_number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (Trim(line).empty()) continue;
    std::vector<std::string> fields = Tokenize(line);
    if (table.columns_.empty()) {
      if (line_number == 1 && line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) {
        fields = Tokenize(line.substr(3));  // UTF-8 byte-order mark
      }
      table.columns_ = fields;
      continue;
    }
    GLVL_CHECK_ARG(fields.size() <= table.columns_.size(),
                   path << ":" << line_number << ": " << fields.size()
                        << " fields, but the header has " << table.columns_.size() << " ("
                        << Join(table.columns_) << ")");
    table.cells_.push_back(std::move(fields));
    table.lines_.push_back(line_number);
  }
  GLVL_CHECK_ARG(!table.columns_.empty(), path << ": empty CSV file, expected a header row");
  return table;
}

int CsvTable::FindColumn(const std::vector<std::string>& names) const {
  for (const std::string& name : names) {
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      if (ToLower(columns_[i]) == ToLower(name)) return static_cast<int>(i);
    }
  }
  return -1;
}

int CsvTable::Column(const std::vector<std::string>& names) const {
  const int column = FindColumn(names);
  GLVL_CHECK_ARG(column >= 0, path_ << ": no column " << Join(names, " or ")
                                    << "; the header has: " << Join(columns_));
  return column;
}

const std::string& CsvTable::Text(std::size_t row, int column) const {
  static const std::string kEmpty;
  GLVL_CHECK(row < cells_.size() && column >= 0);
  const auto& fields = cells_[row];
  return static_cast<std::size_t>(column) < fields.size() ? fields[column] : kEmpty;
}

double CsvTable::Number(std::size_t row, int column) const {
  double value = 0;
  const std::string& text = Text(row, column);
  GLVL_CHECK_ARG(ParseDouble(text, &value), path_ << ":" << lines_[row] << ": column '"
                                                  << columns_[column] << "' = '" << text
                                                  << "' is not a number");
  return value;
}

}  // namespace glvl
