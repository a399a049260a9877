#pragma once
// Chrome trace-event JSON ("traceEvents" array of "ph":"X" complete events, microseconds),
// which chrome://tracing and ui.perfetto.dev open. Format reference: "Trace Event Format",
// Google, docs.google.com/document/d/1CvAClvFfyA5R-PhYUmn5OOQtYMH4h6I0nSsKchNAySU.
//
// Layout: process "bounce GPU" with two tracks: "GPU passes" (one event per pass per frame)
// and "GPU frames" (one event per frame). Frame f starts at its CPU start time (relative to
// the first frame), or where frame f-1 ended on the GPU if that is later, so frames never
// overlap. Passes sit at their measured offsets inside their frame; a pass that starts before
// the previous one ended (GPU pipelining) is drawn from that end so the slices stay disjoint
// (trace viewers mis-nest partly overlapping slices); its args keep the measured numbers.
#include <filesystem>
#include <span>
#include <string>

#include "engine/profile/frame_timing.h"

namespace bounce::profile {

std::string chromeTraceJson(std::span<const FrameTiming> frames);

// Throws bounce::Error naming the path when it cannot be written.
void writeChromeTrace(std::span<const FrameTiming> frames, const std::filesystem::path& path);

}  // namespace bounce::profile
