#include "libglvl/util/csv.h"

#include <stdexcept>

#include "tests/test_util.h"

namespace glvl {
namespace {

TEST_CASE("CsvTable: quoted names and spaces after commas, as published by wildnav", "[util]") {
  test::TempDir dir;
  const std::string path = dir.File("map.csv");
  test::WriteText(path,
                  "Filename, Top_left_lat,Top_left_lon,Bottom_right_lat,Bottom_right_long\r\n"
                  "\"sat_map_00.png\",   60.403962,    22.460441,   60.402409,    22.464059\r\n"
                  "\r\n"
                  "\"a, b.png\",  1.5,  -2,  3e1,  4\r\n");
  CsvTable table = CsvTable::Read(path);
  REQUIRE(table.rows() == 2);
  CHECK(table.columns().size() == 5);
  const int name = table.Column({"filename"});
  const int lon = table.Column({"bottom_right_lon", "Bottom_right_long"});
  CHECK(table.Text(0, name) == "sat_map_00.png");
  CHECK(table.Number(0, lon) == 22.464059);
  CHECK(table.Text(1, name) == "a, b.png");
  CHECK(table.Number(1, table.Column({"Top_left_lon"})) == -2.0);
  CHECK(table.Number(1, table.Column({"Bottom_right_lat"})) == 30.0);
  CHECK(table.Line(1) == 4);
}

TEST_CASE("CsvTable: a missing column lists the header", "[util]") {
  test::TempDir dir;
  const std::string path = dir.File("truth.csv");
  test::WriteText(path, "frame,latitude\nA.JPG,1\n");
  CsvTable table = CsvTable::Read(path);
  GLVL_CHECK_THROWS(table.Column({"lon", "longitude"}), std::invalid_argument,
                    "truth.csv: no column lon or longitude; the header has: frame, latitude");
}

TEST_CASE("CsvTable: a non-numeric cell names file, line, column and text", "[util]") {
  test::TempDir dir;
  const std::string path = dir.File("t.csv");
  test::WriteText(path, "frame,lat\nA,1.0\nB,north\nC,\n");
  CsvTable table = CsvTable::Read(path);
  CHECK(table.Number(0, 1) == 1.0);
  GLVL_CHECK_THROWS(table.Number(1, 1), std::invalid_argument,
                    "t.csv:3: column 'lat' = 'north' is not a number");
  GLVL_CHECK_THROWS(table.Number(2, 1), std::invalid_argument, "t.csv:4: column 'lat' = ''");
}

TEST_CASE("CsvTable: bad files", "[util]") {
  test::TempDir dir;
  GLVL_CHECK_THROWS(CsvTable::Read(dir.File("none.csv")), std::runtime_error, "none.csv");
  test::WriteText(dir.File("empty.csv"), "\n\n");
  GLVL_CHECK_THROWS(CsvTable::Read(dir.File("empty.csv")), std::invalid_argument, "empty CSV");
  test::WriteText(dir.File("wide.csv"), "a,b\n1,2,3\n");
  GLVL_CHECK_THROWS(CsvTable::Read(dir.File("wide.csv")), std::invalid_argument,
                    "wide.csv:2: 3 fields, but the header has 2 (a, b)");
}

}  // namespace
}  // namespace glvl
