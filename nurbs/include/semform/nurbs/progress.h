#pragma once

// Progress of long stages (sampling, checks, class validation), reported to
// whoever installed a sink: the command line shows it on a terminal. It
// never changes a result; with no sink installed a step costs one atomic
// increment and one atomic load.

#include <atomic>
#include <cstddef>

namespace semform {

class ProgressSink {
public:
  virtual ~ProgressSink() = default;
  /// `done` of `total` items of `stage` are finished. Called from any
  /// thread, possibly concurrently; must be cheap and must not throw.
  virtual void update(const char* stage, std::size_t done, std::size_t total) noexcept = 0;
};

/// Installs the process's sink (nullptr removes it); the caller keeps it
/// alive while installed.
void setProgressSink(ProgressSink* sink);

/// One stage's counter: step() as each item finishes (thread-safe).
class ProgressStage {
public:
  ProgressStage(const char* stage, std::size_t total);
  void step();

private:
  const char* stage_;
  std::size_t total_;
  std::atomic<std::size_t> done_{0};
};

} // namespace semform
