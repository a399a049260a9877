#pragma once
// The path tracer's tasks (tiles of a pass, chunks of irradiance queries) on TBB threads
// (private to engine/pathtrace).
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cstddef>

#include "engine/pathtrace/path_integrator.h"

#if defined(__SSE__) || defined(__x86_64__)
#include <xmmintrin.h>
#define BOUNCE_HAVE_MXCSR 1
#endif

namespace bounce::pathtrace {

// Denormals flushed to zero (FTZ | DAZ) on this thread while it lives: Embree's advice.
struct FlushDenormals {
#ifdef BOUNCE_HAVE_MXCSR
  unsigned saved = _mm_getcsr();
  FlushDenormals() { _mm_setcsr(saved | 0x8040); }
  ~FlushDenormals() { _mm_setcsr(saved); }
#endif
};

inline bool cancelRequested(const std::atomic<bool>* cancel) {
  return cancel && cancel->load(std::memory_order_relaxed);
}

// Runs task(index, scratch, counters) for every index in [begin, end) in `arena`, denormals
// flushed, each thread with its own scratch; the threads' counters are added to `total`.
// Returns false when `cancel` stopped it before every task ran.
template <class Task>
bool runTasks(tbb::task_arena& arena, size_t begin, size_t end, const std::atomic<bool>* cancel, Counters& total,
              const Task& task) {
  std::atomic<uint64_t> rays{0}, dropped{0};
  std::atomic<bool> aborted{false};
  arena.execute([&] {
    tbb::parallel_for(tbb::blocked_range<size_t>(begin, end, 1), [&](const tbb::blocked_range<size_t>& range) {
      const FlushDenormals ftz;
      Counters c;
      thread_local Tracer::Scratch sc;
      for (size_t index = range.begin(); index != range.end(); ++index) {
        if (cancelRequested(cancel)) {
          aborted = true;
          break;
        }
        task(index, sc, c);
      }
      rays += c.rays;
      dropped += c.dropped;
    });
  });
  total.rays += rays;
  total.dropped += dropped;
  return !aborted;
}

}  // namespace bounce::pathtrace
