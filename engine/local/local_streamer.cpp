#include "engine/local/local_streamer.h"

#include <chrono>

#include "engine/error.h"

namespace bounce::local {
namespace {

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace

LocalSnapshot snapshotOf(const LocalMatrix& matrix) {
  LocalSnapshot snapshot;
  const LocalOperator& op = matrix.op();
  snapshot.capacity = op.capacity();
  snapshot.patchInSlot.resize(op.capacity());
  for (uint32_t s = 0; s < op.capacity(); ++s) {
    snapshot.patchInSlot[s] = matrix.patchIn(s);
    snapshot.albedo.push_back(op.albedo(s));
    snapshot.rows.push_back(op.row(s));
    snapshot.outside.push_back(matrix.outsideRow(s));
  }
  for (int c = 0; c < 3; ++c) snapshot.resolvent[c].assign(op.resolvent(c).begin(), op.resolvent(c).end());
  return snapshot;
}

LocalStreamer::LocalStreamer(std::vector<PatchSite> sites, std::vector<glm::vec3> albedo, RowSource rows,
                             const StreamerOptions& options)
    : options_(options),
      set_(std::move(sites), options.set),
      matrix_(std::move(albedo), options.set.budget, std::move(rows)) {
  if (!(options.driftBound > 0) || options.driftCheckEvery == 0)
    throw Error("local streamer: the drift bound must be > 0 and checked every 1 or more updates");
  worker_ = std::thread([this] { run(); });
}

LocalStreamer::~LocalStreamer() {
  {
    std::lock_guard lock(mutex_);
    stop_ = true;
  }
  wake_.notify_all();
  worker_.join();
}

void LocalStreamer::setViewer(const Viewer& viewer, std::vector<float> light) {
  {
    std::lock_guard lock(mutex_);
    viewer_ = viewer;
    light_ = std::move(light);
    pending_ = true;
  }
  wake_.notify_all();
}

std::shared_ptr<const LocalSnapshot> LocalStreamer::latest(uint64_t since) const {
  std::lock_guard lock(mutex_);
  return published_ && published_->version > since ? published_ : nullptr;
}

void LocalStreamer::waitUntilIdle() const {
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [this] { return (!pending_ && !busy_) || stop_ || error_; });
}

LocalStreamer::Check LocalStreamer::check() {
  // Idle and held: the worker takes the lock before it starts an update.
  std::unique_lock lock(mutex_);
  idle_.wait(lock, [this] { return (!pending_ && !busy_) || stop_ || error_; });
  Check c;
  c.size = matrix_.size();
  const auto start = std::chrono::steady_clock::now();
  c.drift = matrix_.op().drift();  // one fresh factorization per channel
  c.refreshSeconds = secondsSince(start);
  return c;
}

std::optional<std::string> LocalStreamer::error() const {
  std::lock_guard lock(mutex_);
  return error_;
}

void LocalStreamer::run() {
  for (;;) {
    Viewer viewer;
    std::vector<float> light;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [this] { return pending_ || stop_; });
      if (stop_) return;
      viewer = *viewer_;
      light = light_;
      pending_ = false;
      busy_ = true;
    }
    try {
      // Update until the set holds what the viewer calls for, or a newer viewer arrives.
      for (;;) {
        const auto start = std::chrono::steady_clock::now();
        const SetChange change = set_.update(viewer, light);
        if (change.empty()) break;
        matrix_.apply(change);
        const double updateSeconds = secondsSince(start);
        ++updates_;
        double drift = 0;  // measured every driftCheckEvery updates (a fresh factorization: not the update's cost)
        if (updates_ % options_.driftCheckEvery == 0) {
          drift = matrix_.op().drift();
          if (drift > options_.driftBound) {
            matrix_.op().refresh();
            ++refreshes_;
          }
        }
        const auto snapshotStart = std::chrono::steady_clock::now();
        auto snapshot = std::make_shared<LocalSnapshot>(snapshotOf(matrix_));
        snapshot->snapshotSeconds = secondsSince(snapshotStart);
        snapshot->drift = drift;
        snapshot->changed = uint32_t(change.entering.size() + change.leaving.size());
        snapshot->updates = updates_;
        snapshot->refreshes = refreshes_;
        snapshot->updateSeconds = updateSeconds;
        std::lock_guard lock(mutex_);
        snapshot->version = (published_ ? published_->version : 0) + 1;
        published_ = std::move(snapshot);
        if (pending_ || stop_) break;
      }
    } catch (const std::exception& e) {
      std::lock_guard lock(mutex_);
      error_ = e.what();
      busy_ = false;
      idle_.notify_all();
      return;  // the set and the operator may disagree now: no more updates
    }
    std::lock_guard lock(mutex_);
    busy_ = false;
    idle_.notify_all();
  }
}

}  // namespace bounce::local
