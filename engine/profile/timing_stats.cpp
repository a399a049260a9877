#include "engine/profile/timing_stats.h"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <numeric>
#include <unordered_map>

#include "engine/profile/text_file.h"

namespace bounce::profile {

TimingStats computeStats(std::vector<double> samples) {
  TimingStats s;
  s.count = samples.size();
  if (samples.empty()) return s;
  std::sort(samples.begin(), samples.end());
  s.minMs = samples.front();
  s.maxMs = samples.back();
  s.meanMs = std::accumulate(samples.begin(), samples.end(), 0.0) / double(samples.size());
  size_t mid = samples.size() / 2;
  s.medianMs = samples.size() % 2 ? samples[mid] : 0.5 * (samples[mid - 1] + samples[mid]);
  return s;
}

std::vector<PassStats> computePassStats(std::span<const FrameTiming> frames) {
  std::vector<std::string> order;  // first-seen order
  std::unordered_map<std::string, std::vector<double>> samples;
  std::unordered_map<std::string, double> thisFrame;
  for (const FrameTiming& frame : frames) {
    thisFrame.clear();
    for (const PassTiming& pass : frame.passes) {
      if (!samples.count(pass.pass) && !thisFrame.count(pass.pass)) order.push_back(pass.pass);
      thisFrame[pass.pass] += pass.gpuMs;
    }
    for (const auto& [name, ms] : thisFrame) samples[name].push_back(ms);
  }
  std::vector<PassStats> result;
  result.reserve(order.size());
  for (const std::string& name : order)
    result.push_back({name, computeStats(std::move(samples[name]))});
  return result;
}

TimingStats computeFrameStats(std::span<const FrameTiming> frames) {
  std::vector<double> samples;
  samples.reserve(frames.size());
  for (const FrameTiming& frame : frames) samples.push_back(frame.gpuMs);
  return computeStats(std::move(samples));
}

namespace {

std::string fixed3(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.3f", v);
  return buf;
}

std::vector<std::string> tableRow(const std::string& name, const TimingStats& s) {
  return {name,          std::to_string(s.count), fixed3(s.meanMs), fixed3(s.medianMs),
          fixed3(s.minMs), fixed3(s.maxMs)};
}

nlohmann::ordered_json statsObject(const TimingStats& s) {
  return {{"frames", s.count},      {"mean_ms", s.meanMs}, {"median_ms", s.medianMs},
          {"min_ms", s.minMs},      {"max_ms", s.maxMs}};
}

}  // namespace

std::string formatSummaryTable(std::span<const FrameTiming> frames) {
  if (frames.empty()) return "(no GPU frames profiled)\n";
  std::vector<std::vector<std::string>> rows;
  rows.push_back({"pass", "frames", "mean ms", "median ms", "min ms", "max ms"});
  for (const PassStats& p : computePassStats(frames)) rows.push_back(tableRow(p.pass, p.stats));
  const size_t frameRow = rows.size();
  rows.push_back(tableRow("frame (GPU)", computeFrameStats(frames)));

  std::vector<size_t> width(rows[0].size(), 0);
  for (const auto& row : rows)
    for (size_t c = 0; c < row.size(); ++c) width[c] = std::max(width[c], row[c].size());

  std::string out;
  auto rule = [&] {
    size_t total = 0;
    for (size_t w : width) total += w;
    out += std::string(total + 2 * (width.size() - 1), '-') + '\n';
  };
  for (size_t r = 0; r < rows.size(); ++r) {
    if (r == 1 || r == frameRow) rule();
    for (size_t c = 0; c < rows[r].size(); ++c) {
      const std::string& cell = rows[r][c];
      std::string pad(width[c] - cell.size(), ' ');
      if (c > 0) out += "  ";
      out += c == 0 ? cell + pad : pad + cell;  // names left-aligned, numbers right-aligned
    }
    out += '\n';
  }
  return out;
}

std::string statsJson(std::span<const FrameTiming> frames) {
  nlohmann::ordered_json passes = nlohmann::ordered_json::array();
  for (const PassStats& p : computePassStats(frames)) {
    nlohmann::ordered_json entry = {{"name", p.pass}};
    entry.update(statsObject(p.stats));
    passes.push_back(std::move(entry));
  }
  nlohmann::ordered_json doc = {{"frames", frames.size()},
                                {"frame_gpu_ms", statsObject(computeFrameStats(frames))},
                                {"passes", std::move(passes)}};
  // Replace rather than throw on invalid UTF-8 in a pass name.
  return doc.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) + '\n';
}

void writeStatsJson(std::span<const FrameTiming> frames, const std::filesystem::path& path) {
  writeTextFile(path, statsJson(frames), "GPU pass statistics");
}

}  // namespace bounce::profile
