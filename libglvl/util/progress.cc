#include "libglvl/util/progress.h"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <ostream>

namespace glvl {

ProgressBar::ProgressBar(std::ostream& out, std::string label, bool interactive)
    : out_(out), label_(std::move(label)), interactive_(interactive) {}

ProgressBar::ProgressBar(std::ostream& out, std::string label, bool interactive, std::string unit)
    : out_(out), label_(std::move(label)), unit_(std::move(unit)), interactive_(interactive) {}

bool ProgressBar::IsTerminal(int fd) { return isatty(fd) != 0; }

void ProgressBar::Update(std::size_t done, std::size_t total, const std::string& status) {
  const bool new_stage = started_ && (total != last_total_ || done < last_done_);
  if (new_stage && interactive_) out_ << "\n";
  if (!started_ || new_stage) {
    // The clock starts at a stage's first count: what ran before it (an estimate read ahead, a
    // map opened) is not the stage's rate.
    timer_ = Timer();
    first_done_ = done;
    last_decile_ = -1;
  }
  started_ = true;
  last_done_ = done;
  last_total_ = total;
  const double fraction = total == 0 ? 1.0 : std::min(1.0, static_cast<double>(done) / total);
  const double elapsed = timer_.Seconds();
  const std::size_t counted = done - std::min(first_done_, done);
  const double eta = counted == 0 ? 0.0 : elapsed / counted * (total - std::min(done, total));
  char times[128];
  int length = std::snprintf(times, sizeof(times), "%.1fs elapsed, %.1fs left", elapsed, eta);
  if (!unit_.empty() && counted > 0 && elapsed > 0) {
    std::snprintf(times + length, sizeof(times) - length, ", %.1f %s/s", counted / elapsed,
                  unit_.c_str());
  }
  if (interactive_) {
    constexpr int kWidth = 30;
    const int filled = static_cast<int>(fraction * kWidth + 0.5);
    out_ << "\r" << label_ << " [" << std::string(filled, '#') << std::string(kWidth - filled, '.')
         << "] " << done << "/" << total << "  " << times;
    if (!status.empty()) out_ << "  " << status;
    out_ << "\x1b[K" << std::flush;  // clear the rest of the line
  } else {
    const int decile = static_cast<int>(fraction * 10);
    if (decile != last_decile_) {
      out_ << label_ << ": " << done << "/" << total << " (" << times << ")\n" << std::flush;
      last_decile_ = decile;
    }
  }
}

void ProgressBar::Finish() {
  if (finished_) return;
  finished_ = true;
  if (interactive_) out_ << "\n" << std::flush;
}

}  // namespace glvl
