#pragma once
// The local matrix kept up to date on a worker thread, so that no frame waits for it
// (docs/radiosity.md, "The local matrix"). The frame thread hands the worker the viewer
// (and, when it has them, the patches' radiosity luminance for the importance) and takes the
// newest published operator when there is one; neither call blocks on the worker's work:
//   setViewer()  stores the viewer for the next update (a short lock, never held while the
//                worker computes)
//   latest()     the newest published snapshot, or null if none is newer than `since`
// The worker ranks the patches (LocalSet), applies the change to its LocalMatrix (the exact
// downdate and bordered update: about a second at 4096 slots on 2 cores), refreshes when the
// drift passes a bound, and publishes a snapshot: the set's slots, each slot's form-factor
// row over the slots, albedo, and R per channel in fp32, what the GPU passes upload.
// Why a CPU thread with BLAS: the updates are dense level-3 products over the whole operator,
// which BLAS runs near the machine's peak; on a GPU they would compete with the frame.
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include "engine/local/local_matrix.h"
#include "engine/local/local_set.h"

namespace bounce::local {

struct LocalSnapshot {
  uint64_t version = 0;        // 1, 2, ... (0: none yet)
  uint32_t capacity = 0;
  std::vector<int> patchInSlot;  // slot -> patch (-1 free)
  std::vector<glm::vec3> albedo;  // per slot
  std::vector<std::vector<Coupling>> rows;  // F per slot, in slots
  std::vector<std::vector<std::pair<uint32_t, float>>> outside;  // F per slot toward outside patches
  std::vector<float> resolvent[3];          // R_c, capacity^2, row-major, fp32
  double drift = 0;            // of the operator this was taken from (when measured; else 0)
  uint32_t updates = 0, refreshes = 0;  // applied so far
  uint32_t changed = 0;        // patches that entered or left in the last update
  double updateSeconds = 0;    // of the last update: the ranking and the operator's downdate and update
  double snapshotSeconds = 0;  // then taking this snapshot (R to fp32, the rows)
};

// The snapshot of a local matrix's current operator (version, drift and counts left for the
// caller to fill).
LocalSnapshot snapshotOf(const LocalMatrix& matrix);

struct StreamerOptions {
  LocalSetOptions set;
  double driftBound = 1e-6;     // refresh (a fresh factorization) when drift() passes it
  uint32_t driftCheckEvery = 16;  // measure the drift every this many updates (it costs a refresh)
};

class LocalStreamer {
 public:
  // sites, albedo: per patch of the scene; rows: as LocalMatrix takes them, read on the worker.
  // Throws bounce::Error for bad options (LocalSet's, LocalMatrix's). The worker starts at once.
  LocalStreamer(std::vector<PatchSite> sites, std::vector<glm::vec3> albedo, RowSource rows,
                const StreamerOptions& options);
  ~LocalStreamer();  // stops the worker after its current update
  LocalStreamer(const LocalStreamer&) = delete;
  LocalStreamer& operator=(const LocalStreamer&) = delete;

  void setViewer(const Viewer& viewer, std::vector<float> light = {});
  // The newest snapshot if its version is above `since`, else null. Never waits for an update.
  std::shared_ptr<const LocalSnapshot> latest(uint64_t since) const;
  // Waits until the worker has nothing left to do for the last viewer (tests, benchmarks).
  void waitUntilIdle() const;
  // Waits until idle, then measures the operator's drift against a fresh factorization and
  // the seconds that factorization took (benchmarks: what a rebuild of the set costs).
  struct Check {
    double drift = 0, refreshSeconds = 0;
    uint32_t size = 0;  // patches in the set
  };
  Check check();
  // The first error the worker met (a damaged store chunk, ...), if any; the last good
  // snapshot stays published.
  std::optional<std::string> error() const;

 private:
  void run();

  StreamerOptions options_;
  LocalSet set_;
  LocalMatrix matrix_;
  mutable std::mutex mutex_;
  mutable std::condition_variable wake_, idle_;
  std::optional<Viewer> viewer_;
  std::vector<float> light_;
  bool pending_ = false, busy_ = false, stop_ = false;
  std::shared_ptr<const LocalSnapshot> published_;
  std::optional<std::string> error_;
  uint32_t updates_ = 0, refreshes_ = 0;
  std::thread worker_;
};

}  // namespace bounce::local
