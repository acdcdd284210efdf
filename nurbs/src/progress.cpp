#include "semform/nurbs/progress.h"

namespace semform {

namespace {
std::atomic<ProgressSink*> gSink{nullptr};
} // namespace

void setProgressSink(ProgressSink* sink) {
  gSink.store(sink, std::memory_order_release);
}

ProgressStage::ProgressStage(const char* stage, std::size_t total) : stage_(stage), total_(total) {
  if (ProgressSink* s = gSink.load(std::memory_order_acquire); s && total > 0)
    s->update(stage_, 0, total_);
}

void ProgressStage::step() {
  const std::size_t done = done_.fetch_add(1, std::memory_order_relaxed) + 1;
  if (ProgressSink* s = gSink.load(std::memory_order_acquire))
    s->update(stage_, done, total_);
}

} // namespace semform
