#include "libglvl/util/progress.h"

#include <algorithm>
#include <chrono>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_util.h"

namespace glvl {
namespace {

// The "label: done/total" heads of a plain (not interactive) bar's lines.
std::vector<std::string> Heads(const std::string& text) {
  std::vector<std::string> heads;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) heads.push_back(line.substr(0, line.find(" (")));
  return heads;
}

TEST_CASE("ProgressBar: a plain line per tenth, each stage on lines of its own", "[util]") {
  std::ostringstream out;
  ProgressBar bar(out, "index", false);
  // What runs before the first count (an estimate read ahead) is not the stage's time.
  std::this_thread::sleep_for(std::chrono::milliseconds(200));
  for (std::size_t done = 1; done <= 4; ++done) bar.Update(done, 4);  // the cells
  bar.Update(4, 4);                                                // told again: no new stage
  bar.Update(8, 8);  // the patches, all at once: a new total starts their stage
  bar.Update(1, 8);  // a count below the last: a new stage again
  bar.Finish();
  CHECK(Heads(out.str()) == std::vector<std::string>{"index: 1/4", "index: 2/4", "index: 3/4",
                                                     "index: 4/4", "index: 8/8", "index: 1/8"});
  // Each line gives the time spent and the time left at its stage's rate.
  CHECK(out.str().find("index: 1/4 (0.0s elapsed, 0.0s left)") == 0);
  CHECK(out.str().find("s elapsed, 0.0s left)") != std::string::npos);
}

TEST_CASE("ProgressBar: an interactive bar redraws one line per stage", "[util]") {
  std::ostringstream out;
  ProgressBar bar(out, "index", true, "frames");
  bar.Update(1, 2, "a.jpg");
  bar.Update(2, 2, "b.jpg");
  bar.Update(1, 3);
  bar.Finish();
  const std::string text = out.str();
  CHECK(std::count(text.begin(), text.end(), '\r') == 3);
  CHECK(std::count(text.begin(), text.end(), '\n') == 2);  // the first stage's, then Finish()'s
  CHECK(text.find("] 2/2") < text.find("\n"));
  CHECK(text.find("b.jpg") != std::string::npos);
  CHECK(text.find("frames/s") != std::string::npos);
}

}  // namespace
}  // namespace glvl
