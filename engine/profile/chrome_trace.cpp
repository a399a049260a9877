#include "engine/profile/chrome_trace.h"

#include <algorithm>
#include <limits>
#include <nlohmann/json.hpp>
#include <vector>

#include "engine/profile/text_file.h"

namespace bounce::profile {
namespace {

using Json = nlohmann::ordered_json;

constexpr int kPid = 1;
constexpr int kPassTrack = 1;
constexpr int kFrameTrack = 2;

Json trackName(const char* metadata, int tid, Json args) {
  return {{"name", metadata}, {"ph", "M"}, {"pid", kPid}, {"tid", tid}, {"args", args}};
}

Json completeEvent(const std::string& name, const char* category, int tid, double startMs,
                   double endMs, Json args) {
  return {{"name", name},          {"cat", category},
          {"ph", "X"},             {"ts", startMs * 1000.0},
          {"dur", (endMs - startMs) * 1000.0},
          {"pid", kPid},           {"tid", tid},
          {"args", std::move(args)}};
}

}  // namespace

std::string chromeTraceJson(std::span<const FrameTiming> frames) {
  Json events = Json::array();
  events.push_back(trackName("process_name", kPassTrack, {{"name", "bounce GPU"}}));
  events.push_back(trackName("thread_name", kPassTrack, {{"name", "GPU passes"}}));
  events.push_back(trackName("thread_name", kFrameTrack, {{"name", "GPU frames"}}));
  events.push_back(trackName("thread_sort_index", kPassTrack, {{"sort_index", 0}}));
  events.push_back(trackName("thread_sort_index", kFrameTrack, {{"sort_index", 1}}));

  const double origin = frames.empty() ? 0.0 : frames.front().cpuStartMs;
  double previousFrameEnd = -std::numeric_limits<double>::infinity();
  for (const FrameTiming& frame : frames) {
    const double frameStart = std::max(frame.cpuStartMs - origin, previousFrameEnd);

    std::vector<const PassTiming*> passes;
    for (const PassTiming& p : frame.passes) passes.push_back(&p);
    std::stable_sort(passes.begin(), passes.end(), [](const PassTiming* a, const PassTiming* b) {
      return a->gpuStartMs < b->gpuStartMs;
    });

    Json passEvents = Json::array();
    double cursor = frameStart;
    for (const PassTiming* p : passes) {
      const double measuredStart = frameStart + p->gpuStartMs;
      const double start = std::max(measuredStart, cursor);
      const double end = std::max(measuredStart + p->gpuMs, start);
      passEvents.push_back(completeEvent(
          p->pass, "pass", kPassTrack, start, end,
          {{"frame", frame.frameIndex}, {"gpu_ms", p->gpuMs}, {"gpu_start_ms", p->gpuStartMs}}));
      cursor = end;
    }
    const double frameEnd = std::max(frameStart + frame.gpuMs, cursor);
    events.push_back(completeEvent("frame " + std::to_string(frame.frameIndex), "frame",
                                   kFrameTrack, frameStart, frameEnd,
                                   {{"frame", frame.frameIndex}, {"gpu_ms", frame.gpuMs}}));
    for (Json& e : passEvents) events.push_back(std::move(e));
    previousFrameEnd = frameEnd;
  }

  // One event per line: compact for long runs, still readable and diffable.
  std::string out = "{\"displayTimeUnit\":\"ms\",\"traceEvents\":[\n";
  for (size_t i = 0; i < events.size(); ++i) {
    if (i) out += ",\n";
    // Replace rather than throw on invalid UTF-8 in a pass name.
    out += events[i].dump(-1, ' ', false, Json::error_handler_t::replace);
  }
  out += "\n]}\n";
  return out;
}

void writeChromeTrace(std::span<const FrameTiming> frames, const std::filesystem::path& path) {
  writeTextFile(path, chromeTraceJson(frames), "Chrome trace");
}

}  // namespace bounce::profile
