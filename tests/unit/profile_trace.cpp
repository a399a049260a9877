// Chrome trace output of bounce::profile: valid JSON, one event per pass per frame, disjoint
// slices in time order, escaped names, errors naming the path.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "engine/error.h"
#include "engine/profile/profiler.h"

using namespace bounce::profile;
using nlohmann::json;

namespace {

std::vector<json> completeEvents(const json& doc, const std::string& category) {
  std::vector<json> out;
  for (const json& e : doc.at("traceEvents"))
    if (e.at("ph") == "X" && e.at("cat") == category) out.push_back(e);
  return out;
}

json parseTrace(const Profiler& p) {
  std::filesystem::path path = std::filesystem::temp_directory_path() /
                               ("bounce_trace_" + std::to_string(::getpid()) + ".json");
  p.writeChromeTrace(path);
  std::ifstream in(path);
  json doc = json::parse(in);  // throws on invalid JSON
  std::filesystem::remove(path);
  return doc;
}

void expectDisjointIncreasing(const std::vector<json>& events) {
  for (size_t i = 1; i < events.size(); ++i) {
    double prevEnd = events[i - 1]["ts"].get<double>() + events[i - 1]["dur"].get<double>();
    EXPECT_GT(events[i]["ts"].get<double>(), events[i - 1]["ts"].get<double>()) << i;
    EXPECT_GE(events[i]["ts"].get<double>(), prevEnd - 1e-6) << i;
  }
}

}  // namespace

TEST(ProfileTrace, OneEventPerPassPerFrameInTimeOrder) {
  Profiler p;
  const char* passes[] = {"shadow", "inject", "gather", "shade", "display"};
  for (int f = 0; f < 4; ++f) {
    p.beginFrame(100 + f, 1000.0 + 16.0 * f);
    double t = 0.0;
    for (const char* name : passes) {
      p.addPass(name, t, 0.5 + 0.1 * f);
      t += 0.5 + 0.1 * f + 0.05;
    }
    p.endFrame(t);
  }
  json doc = parseTrace(p);
  std::vector<json> passEvents = completeEvents(doc, "pass");
  std::vector<json> frameEvents = completeEvents(doc, "frame");
  ASSERT_EQ(passEvents.size(), 4u * 5u);
  ASSERT_EQ(frameEvents.size(), 4u);
  expectDisjointIncreasing(passEvents);
  expectDisjointIncreasing(frameEvents);

  for (size_t i = 0; i < passEvents.size(); ++i) {
    EXPECT_EQ(passEvents[i]["name"], passes[i % 5]);
    EXPECT_EQ(passEvents[i]["args"]["frame"], 100 + i / 5);
    EXPECT_EQ(passEvents[i]["tid"], passEvents[0]["tid"]);  // one GPU pass track
    EXPECT_NE(passEvents[i]["tid"], frameEvents[0]["tid"]);
  }
  // Frames sit at their CPU start times relative to the first frame, in microseconds.
  for (int f = 0; f < 4; ++f) {
    EXPECT_DOUBLE_EQ(frameEvents[f]["ts"].get<double>(), 16000.0 * f);
    EXPECT_EQ(frameEvents[f]["name"], "frame " + std::to_string(100 + f));
  }
  // A pass sits at its offset inside its frame, with its duration.
  EXPECT_NEAR(passEvents[7]["ts"].get<double>(), 16000.0 + 2 * 650.0, 1e-6);
  EXPECT_NEAR(passEvents[7]["dur"].get<double>(), 600.0, 1e-6);
}

TEST(ProfileTrace, FramesLongerThanTheirIntervalDoNotOverlap) {
  Profiler p;
  for (int f = 0; f < 3; ++f) {
    p.beginFrame(f, 10.0 * f);  // 10 ms apart on the CPU, 25 ms each on the GPU
    p.addPass("gather", 0.0, 25.0);
    p.endFrame(25.0);
  }
  json doc = parseTrace(p);
  std::vector<json> frames = completeEvents(doc, "frame");
  ASSERT_EQ(frames.size(), 3u);
  expectDisjointIncreasing(frames);
  expectDisjointIncreasing(completeEvents(doc, "pass"));
  EXPECT_DOUBLE_EQ(frames[2]["ts"].get<double>(), 50000.0);
}

TEST(ProfileTrace, PipelinedPassesAreDrawnDisjointButKeepMeasuredTimes) {
  Profiler p;
  p.beginFrame(0, 0.0);
  p.addPass("a", 0.0, 2.0);
  p.addPass("b", 1.5, 2.0);  // starts before "a" ends
  p.endFrame(3.5);
  std::vector<json> passes = completeEvents(parseTrace(p), "pass");
  ASSERT_EQ(passes.size(), 2u);
  expectDisjointIncreasing(passes);
  EXPECT_NEAR(passes[1]["ts"].get<double>() + passes[1]["dur"].get<double>(), 3500.0, 1e-6);
  EXPECT_DOUBLE_EQ(passes[1]["args"]["gpu_ms"].get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(passes[1]["args"]["gpu_start_ms"].get<double>(), 1.5);
}

TEST(ProfileTrace, NamesWithQuotesAndBackslashesAreEscaped) {
  const std::string nasty = "pass \"quoted\" C:\\dir\\ tab\t newline\n end";
  Profiler p;
  p.beginFrame(0, 0.0);
  p.addPass(nasty, 0.0, 1.0);
  p.endFrame(1.0);
  std::string text = chromeTraceJson(p.frames());
  EXPECT_NE(text.find(R"(\"quoted\")"), std::string::npos);
  EXPECT_NE(text.find(R"(C:\\dir\\)"), std::string::npos);
  std::vector<json> passes = completeEvents(json::parse(text), "pass");
  ASSERT_EQ(passes.size(), 1u);
  EXPECT_EQ(passes[0]["name"], nasty);
}

TEST(ProfileTrace, EmptyProfilerWritesValidTrace) {
  json doc = parseTrace(Profiler{});
  EXPECT_TRUE(doc["traceEvents"].is_array());
  EXPECT_TRUE(completeEvents(doc, "pass").empty());
}

TEST(ProfileTrace, UnwritablePathThrowsNamingPath) {
  const std::string path = "/nonexistent-bounce-dir/trace.json";
  Profiler p;
  p.beginFrame(0, 0.0);
  p.addPass("a", 0.0, 1.0);
  p.endFrame(1.0);
  try {
    p.writeChromeTrace(path);
    FAIL() << "no error";
  } catch (const bounce::Error& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
}
