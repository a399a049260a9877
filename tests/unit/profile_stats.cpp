// Per-pass statistics, the summary table and the statistics JSON of bounce::profile.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <unistd.h>

#include "engine/error.h"
#include "engine/profile/profiler.h"

using namespace bounce::profile;

namespace {

std::vector<std::string> lines(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// Three frames: "shadow" and "gather" every frame, "stream" only in frame 1, "inject" never.
Profiler threeFrames() {
  Profiler p;
  const double shadow[] = {1.0, 3.0, 2.0};
  const double gather[] = {0.5, 0.25, 4.0};
  for (int f = 0; f < 3; ++f) {
    p.beginFrame(f, 16.0 * f);
    p.addPass("shadow", 0.0, shadow[f]);
    if (f == 1) p.addPass("stream", shadow[f], 0.75);
    p.addPass("gather", shadow[f] + 1.0, gather[f]);
    p.endFrame(shadow[f] + 1.0 + gather[f]);
  }
  return p;
}

}  // namespace

TEST(ProfileStats, MedianOfOddCountIsMiddleSample) {
  TimingStats s = computeStats({5.0, 1.0, 3.0});
  EXPECT_EQ(s.count, 3u);
  EXPECT_DOUBLE_EQ(s.medianMs, 3.0);
  EXPECT_DOUBLE_EQ(s.meanMs, 3.0);
  EXPECT_DOUBLE_EQ(s.minMs, 1.0);
  EXPECT_DOUBLE_EQ(s.maxMs, 5.0);
}

TEST(ProfileStats, MedianOfEvenCountIsMeanOfMiddlePair) {
  TimingStats s = computeStats({4.0, 1.0, 10.0, 2.0});
  EXPECT_DOUBLE_EQ(s.medianMs, 3.0);
  EXPECT_DOUBLE_EQ(s.meanMs, 4.25);
  EXPECT_DOUBLE_EQ(s.minMs, 1.0);
  EXPECT_DOUBLE_EQ(s.maxMs, 10.0);
}

TEST(ProfileStats, EmptyAndSingleSample) {
  EXPECT_EQ(computeStats({}).count, 0u);
  TimingStats one = computeStats({0.7});
  EXPECT_DOUBLE_EQ(one.medianMs, 0.7);
  EXPECT_DOUBLE_EQ(one.minMs, 0.7);
  EXPECT_DOUBLE_EQ(one.maxMs, 0.7);
}

TEST(ProfileStats, PassesInFirstSeenOrderWithFrameCounts) {
  std::vector<PassStats> stats = threeFrames().passStats();
  ASSERT_EQ(stats.size(), 3u);
  EXPECT_EQ(stats[0].pass, "shadow");
  EXPECT_EQ(stats[1].pass, "gather");  // seen in frame 0, before "stream" in frame 1
  EXPECT_EQ(stats[2].pass, "stream");
  EXPECT_EQ(stats[0].stats.count, 3u);
  EXPECT_EQ(stats[2].stats.count, 1u);
  EXPECT_DOUBLE_EQ(stats[0].stats.medianMs, 2.0);
  EXPECT_DOUBLE_EQ(stats[1].stats.medianMs, 0.5);
  EXPECT_DOUBLE_EQ(stats[1].stats.meanMs, (0.5 + 0.25 + 4.0) / 3.0);
  EXPECT_DOUBLE_EQ(stats[2].stats.maxMs, 0.75);
}

TEST(ProfileStats, RepeatedPassInOneFrameIsSummed) {
  Profiler p;
  p.beginFrame(0, 0.0);
  p.addPass("blur", 0.0, 1.0);
  p.addPass("blur", 1.0, 2.0);
  p.endFrame(3.0);
  std::vector<PassStats> stats = p.passStats();
  ASSERT_EQ(stats.size(), 1u);
  EXPECT_EQ(stats[0].stats.count, 1u);
  EXPECT_DOUBLE_EQ(stats[0].stats.meanMs, 3.0);
}

TEST(ProfileStats, SummaryTableRowsAreAlignedAndComplete) {
  std::string table = threeFrames().summaryTable();
  std::vector<std::string> rows = lines(table);
  // header, rule, 3 passes, rule, frame row
  ASSERT_EQ(rows.size(), 7u) << table;
  for (const std::string& row : rows) EXPECT_EQ(row.size(), rows[0].size()) << table;

  EXPECT_EQ(rows[0].rfind("pass", 0), 0u);
  for (const char* column : {"frames", "mean ms", "median ms", "min ms", "max ms"})
    EXPECT_NE(rows[0].find(column), std::string::npos) << column;
  EXPECT_EQ(rows[1].find_first_not_of('-'), std::string::npos);
  EXPECT_EQ(rows[2].rfind("shadow ", 0), 0u);
  EXPECT_EQ(rows[3].rfind("gather ", 0), 0u);
  EXPECT_EQ(rows[4].rfind("stream ", 0), 0u);
  EXPECT_EQ(rows[6].rfind("frame (GPU)", 0), 0u);
  EXPECT_EQ(table.find("inject"), std::string::npos);

  // shadow: 3 frames, mean 2, median 2, min 1, max 3; numbers end where their header ends.
  std::istringstream shadow(rows[2]);
  std::string name, frames, mean, median, mn, mx;
  shadow >> name >> frames >> mean >> median >> mn >> mx;
  EXPECT_EQ(frames, "3");
  EXPECT_EQ(mean, "2.000");
  EXPECT_EQ(median, "2.000");
  EXPECT_EQ(mn, "1.000");
  EXPECT_EQ(mx, "3.000");
  const size_t medianHeaderEnd = rows[0].find("median ms") + std::string("median ms").size();
  EXPECT_EQ(rows[2].substr(medianHeaderEnd - 5, 5), "2.000");
  // frame row: frame GPU times 2.5, 4.25, 7.0
  std::istringstream frame(rows[6].substr(std::string("frame (GPU)").size()));
  frame >> frames >> mean >> median >> mn >> mx;
  EXPECT_EQ(frames, "3");
  EXPECT_EQ(median, "4.250");
  EXPECT_EQ(mn, "2.500");
  EXPECT_EQ(mx, "7.000");
}

TEST(ProfileStats, SummaryTableWithoutFrames) {
  Profiler p;
  EXPECT_EQ(p.summaryTable().find("shadow"), std::string::npos);
  EXPECT_FALSE(p.summaryTable().empty());
}

TEST(ProfileStats, StatsJsonRoundTrips) {
  Profiler p = threeFrames();
  std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("bounce_stats_" + std::to_string(::getpid()) + ".json");
  p.writeStatsJson(path);
  std::ifstream in(path);
  nlohmann::json doc = nlohmann::json::parse(in);
  std::filesystem::remove(path);

  EXPECT_EQ(doc["frames"], 3);
  ASSERT_EQ(doc["passes"].size(), 3u);
  std::vector<PassStats> expected = p.passStats();
  for (size_t i = 0; i < expected.size(); ++i) {
    const nlohmann::json& e = doc["passes"][i];
    EXPECT_EQ(e["name"], expected[i].pass);
    EXPECT_EQ(e["frames"], expected[i].stats.count);
    EXPECT_DOUBLE_EQ(e["mean_ms"].get<double>(), expected[i].stats.meanMs);
    EXPECT_DOUBLE_EQ(e["median_ms"].get<double>(), expected[i].stats.medianMs);
    EXPECT_DOUBLE_EQ(e["min_ms"].get<double>(), expected[i].stats.minMs);
    EXPECT_DOUBLE_EQ(e["max_ms"].get<double>(), expected[i].stats.maxMs);
  }
  EXPECT_DOUBLE_EQ(doc["frame_gpu_ms"]["max_ms"].get<double>(), 7.0);
}

TEST(ProfileStats, UnwritableStatsPathThrowsNamingPath) {
  const std::string path = "/nonexistent-bounce-dir/stats.json";
  try {
    threeFrames().writeStatsJson(path);
    FAIL() << "no error";
  } catch (const bounce::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}
