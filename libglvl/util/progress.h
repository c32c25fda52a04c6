// ProgressBar: a one-line terminal progress bar for the command-line tools.
//
// The library itself never prints; long operations take a ProgressCallback, and the tools render
// it with this class.
#pragma once

#include <functional>
#include <iosfwd>
#include <string>

#include "libglvl/util/timer.h"

namespace glvl {

// Called with (done, total) as work advances.
using ProgressCallback = std::function<void(std::size_t done, std::size_t total)>;

class ProgressBar {
 public:
  // Draws on `out` (usually std::cerr). When `interactive` is false (output is not a terminal)
  // it prints a plain line at each 10% step instead of redrawing.
  ProgressBar(std::ostream& out, std::string label, bool interactive);
  // With a `unit` ("frames"), the line also shows the rate: "12.4 frames/s".
  ProgressBar(std::ostream& out, std::string label, bool interactive, std::string unit);

  // Redraws with `done` of `total` complete and an optional short status ("DJI_0018.JPG").
  // A new total, or a count below the last, starts a new stage (an index build's cells, then its
  // patches): the last stage's line is left as it stood and the new one's time is its own. A
  // stage's clock starts at its first count, and its time left is at the rate since.
  void Update(std::size_t done, std::size_t total, const std::string& status = "");
  // Completes the line.
  void Finish();

  // True when file descriptor `fd` is a terminal.
  static bool IsTerminal(int fd);

 private:
  std::ostream& out_;
  std::string label_;
  std::string unit_;
  bool interactive_;
  int last_decile_ = -1;
  bool started_ = false;
  std::size_t first_done_ = 0, last_done_ = 0, last_total_ = 0;
  bool finished_ = false;
  Timer timer_;
};

}  // namespace glvl
