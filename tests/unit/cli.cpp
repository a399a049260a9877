// The apps' command line (apps/common): the parse loop's cursor and its messages, and each
// shared bake flag's range - both ends accepted, just outside rejected with its message - as
// one value (bake, walkthrough) and as the bench's comma-separated lists.
#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <tuple>
#include <vector>

#include "apps/common/args.h"
#include "apps/common/bake_flags.h"
#include "apps/common/cli.h"
#include "engine/error.h"

using namespace bounce;

namespace {

// The message of the bounce::Error that `f` throws ("" when it throws none).
std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

// The arguments through the loop every app runs: shared flags, else unknown.
cli::BakeFlags parseBake(const std::vector<std::string>& args, unsigned accepted = cli::kAllBakeFlags) {
  cli::BakeFlags flags;
  cli::parseFlags(args, [&](cli::Args& a) { return cli::parseBakeFlag(a, flags, accepted); });
  return flags;
}

// As the bake app and the walkthrough parse (parseWithBakeFlags), with no flags of their own.
bake::BakeParams params(const std::vector<std::string>& args) {
  return cli::parseWithBakeFlags(args, cli::kAllBakeFlags, [](cli::Args&) { return false; });
}

std::string bakeError(const std::vector<std::string>& args) {
  return errorOf([&] { params(args); });
}

cli::BakeFlagLists parseLists(const std::vector<std::string>& args) {
  cli::BakeFlagLists lists;
  cli::parseFlags(args, [&](cli::Args& a) { return cli::parseBakeFlagList(a, lists); });
  return lists;
}

std::string listError(const std::vector<std::string>& args) {
  return errorOf([&] { parseLists(args); });
}

}  // namespace

TEST(CliArgs, WalksFlagsAndTakesValues) {
  std::vector<std::string> seen;
  std::string out;
  uint32_t spp = 0;
  bool help = false;
  cli::parseFlags({"--out", "dir", "--quiet", "--spp", "64", "-h"}, [&](cli::Args& a) {
    seen.push_back(a.flag());
    if (a.is("--out")) out = a.value();
    else if (a.is("--spp")) spp = a.number<uint32_t>(1, 1000000);
    else if (a.isHelp()) help = true;
    return true;
  });
  EXPECT_EQ(seen, (std::vector<std::string>{"--out", "--quiet", "--spp", "-h"}));
  EXPECT_EQ(out, "dir");
  EXPECT_EQ(spp, 64u);
  EXPECT_TRUE(help);
}

TEST(CliArgs, MissingValueAndUnknownOption) {
  EXPECT_EQ(bakeError({"--rays"}), "--rays: missing value");
  EXPECT_EQ(bakeError({"--patches", "64", "--frobnicate"}), "unknown option --frobnicate (see --help)");
  // A flag's value may look like a flag: it is taken as the value, and judged as one.
  EXPECT_EQ(bakeError({"--patches", "--rays"}), "--patches --rays: expected a number in 1..1000000");
}

TEST(CliArgs, NumbersAndSizes) {
  EXPECT_EQ(cli::number<int>("--k", "-3", -5, 5), -3);
  EXPECT_EQ(errorOf([] { cli::number<int>("--k", "6", -5, 5); }), "--k 6: expected a number in -5..5");
  EXPECT_EQ(errorOf([] { cli::number<int>("--k", "1x", -5, 5); }), "--k 1x: expected a number in -5..5");
  EXPECT_EQ(errorOf([] { cli::number<int>("--k", "", -5, 5); }), "--k : expected a number in -5..5");
  const cli::Size size = cli::imageSize("--size", "1x16384");
  EXPECT_EQ(size.width, 1u);
  EXPECT_EQ(size.height, 16384u);
  EXPECT_EQ(errorOf([] { cli::imageSize("--size", "0x5"); }), "--size 0: expected a number in 1..16384");
  EXPECT_EQ(errorOf([] { cli::imageSize("--size", "16x16385"); }), "--size 16385: expected a number in 1..16384");
  EXPECT_EQ(errorOf([] { cli::imageSize("--size", "640"); }), "--size 640: expected WxH, e.g. 1280x720");
  EXPECT_EQ(errorOf([] { cli::imageSize("--size", "15x15", 16); }), "--size 15: expected a number in 16..16384");
  EXPECT_EQ(cli::split("a,,b"), (std::vector<std::string>{"a", "", "b"}));
  EXPECT_EQ(cli::split(""), (std::vector<std::string>{""}));
}

TEST(CliBakeFlags, DefaultsAreTheBakeParamsDefaults) {
  auto fields = [](const bake::BakeParams& p) {
    return std::tie(p.patches.targetCount, p.patches.patchSize, p.patches.samplesPerPatch, p.formFactors.raysPerPatch,
                    p.formFactors.seed, p.formFactors.jobs, p.bounces, p.compression, p.dropBudget, p.firstBounce,
                    p.senderSamples, p.vertexGather.rays);
  };
  const bake::BakeParams p = params({}), d;
  EXPECT_EQ(fields(p), fields(d));
  EXPECT_EQ(p.vertexGather.seed, d.formFactors.seed);
}

TEST(CliBakeFlags, Patches) {
  EXPECT_EQ(params({"--patches", "1"}).patches.targetCount, 1u);
  EXPECT_EQ(params({"--patches", "1000000"}).patches.targetCount, 1000000u);
  EXPECT_EQ(bakeError({"--patches", "0"}), "--patches 0: expected a number in 1..1000000");
  EXPECT_EQ(bakeError({"--patches", "1000001"}), "--patches 1000001: expected a number in 1..1000000");
  EXPECT_EQ(bakeError({"--patches", "12x"}), "--patches 12x: expected a number in 1..1000000");
}

TEST(CliBakeFlags, PatchSize) {
  EXPECT_EQ(params({"--patch-size", "0.5"}).patches.patchSize, 0.5f);
  EXPECT_EQ(params({"--patch-size", "1e-30"}).patches.patchSize, 1e-30f);
  for (const char* bad : {"0", "-1", "inf", "nan", "abc", ""})
    EXPECT_EQ(bakeError({"--patch-size", bad}),
              std::string("--patch-size ") + bad + ": expected a size > 0 in scene units");
  EXPECT_EQ(bakeError({"--patches", "100", "--patch-size", "0.5"}), "--patches and --patch-size: give one of them");
}

TEST(CliBakeFlags, Rays) {
  EXPECT_EQ(params({"--rays", "16"}).formFactors.raysPerPatch, 16u);
  EXPECT_EQ(params({"--rays", "1048576"}).formFactors.raysPerPatch, 1048576u);
  EXPECT_EQ(bakeError({"--rays", "15"}), "--rays 15: expected a number in 16..1048576");
  EXPECT_EQ(bakeError({"--rays", "1048577"}), "--rays 1048577: expected a number in 16..1048576");
}

TEST(CliBakeFlags, InjectionSamples) {
  EXPECT_EQ(params({"--samples", "1"}).patches.samplesPerPatch, 1u);
  EXPECT_EQ(params({"--samples", "64"}).patches.samplesPerPatch, 64u);
  EXPECT_EQ(bakeError({"--samples", "0"}), "--samples 0: expected a number in 1..64");
  EXPECT_EQ(bakeError({"--samples", "65"}), "--samples 65: expected a number in 1..64");
}

TEST(CliBakeFlags, VertexGather) {
  EXPECT_EQ(params({"--vertex-gather", "0"}).vertexGather.rays, 0u);
  EXPECT_EQ(params({"--vertex-gather", "16"}).vertexGather.rays, 16u);
  EXPECT_EQ(params({"--vertex-gather", "1023"}).vertexGather.rays, 1023u);
  EXPECT_EQ(bakeError({"--vertex-gather", "15"}), "--vertex-gather 15: 0 (none) or 16..1023 rays per vertex");
  EXPECT_EQ(bakeError({"--vertex-gather", "1024"}), "--vertex-gather 1024: expected a number in 0..1023");
}

TEST(CliBakeFlags, Bounces) {
  EXPECT_EQ(params({"--bounces", "1"}).bounces, 1);
  EXPECT_EQ(params({"--bounces", "16"}).bounces, 16);
  EXPECT_EQ(params({"--bounces", "inf"}).bounces, bake::kInfiniteBounces);
  EXPECT_EQ(bakeError({"--bounces", "0"}), "--bounces 0: expected a number in 1..16");
  EXPECT_EQ(bakeError({"--bounces", "17"}), "--bounces 17: expected a number in 1..16");
  EXPECT_EQ(bakeError({"--bounces", "-1"}), "--bounces -1: expected a number in 1..16");
}

TEST(CliBakeFlags, Compression) {
  EXPECT_EQ(params({"--compression", "block16"}).compression, bake::Compression::Block16);
  EXPECT_EQ(params({"--compression", "block8"}).compression, bake::Compression::Block8);
  EXPECT_EQ(params({"--compression", "none"}).compression, bake::Compression::None);
  EXPECT_EQ(bakeError({"--compression", "zip"}), "--compression zip: use block16, block8 or none");
}

TEST(CliBakeFlags, DropBudget) {
  EXPECT_EQ(params({"--drop-budget", "0"}).dropBudget, 0.0f);
  EXPECT_EQ(params({"--drop-budget", "0.05"}).dropBudget, 0.05f);  // the top end, as a float
  for (const char* bad : {"0.051", "-0.001", "nan", "x"})
    EXPECT_EQ(bakeError({"--drop-budget", bad}),
              std::string("--drop-budget ") + bad +
                  ": expected a fraction of a receiver's light in 0..0.05 (0: keep every block)");
}

TEST(CliBakeFlags, FirstBounceAndSenderSamples) {
  EXPECT_EQ(params({"--first-bounce", "auto"}).firstBounce, bake::FirstBounce::Auto);
  EXPECT_EQ(params({"--first-bounce", "separate"}).firstBounce, bake::FirstBounce::Separate);
  EXPECT_EQ(params({"--first-bounce", "in-matrix"}).firstBounce, bake::FirstBounce::InMatrix);
  EXPECT_EQ(bakeError({"--first-bounce", "both"}),
            "--first-bounce: first bounce 'both': expected auto, separate or in-matrix");
  EXPECT_TRUE(params({"--sender-samples", "on"}).senderSamples);
  EXPECT_FALSE(params({"--sender-samples", "off"}).senderSamples);
  EXPECT_EQ(bakeError({"--sender-samples", "yes"}), "--sender-samples: 'yes' is not on or off");
}

TEST(CliBakeFlags, SeedAndJobs) {
  EXPECT_EQ(params({"--seed", "0"}).formFactors.seed, 0u);
  const bake::BakeParams p = params({"--seed", "4294967295"});
  EXPECT_EQ(p.formFactors.seed, 4294967295u);
  EXPECT_EQ(p.vertexGather.seed, 4294967295u);  // the vertex gather's rays follow the form factors' seed
  EXPECT_EQ(bakeError({"--seed", "-1"}), "--seed -1: expected a number in 0..4294967295");
  EXPECT_EQ(bakeError({"--seed", "4294967296"}), "--seed 4294967296: expected a number in 0..4294967295");
  EXPECT_EQ(params({"--jobs", "1"}).formFactors.jobs, 1u);
  EXPECT_EQ(params({"--jobs", "1024"}).formFactors.jobs, 1024u);
  EXPECT_EQ(bakeError({"--jobs", "0"}), "--jobs 0: expected a number in 1..1024");
  EXPECT_EQ(bakeError({"--jobs", "1025"}), "--jobs 1025: expected a number in 1..1024");
}

TEST(CliBakeFlags, AnAppTakesItsOwnSubset) {
  const unsigned walkthrough = cli::kAllBakeFlags & ~(cli::kSamplesFlag | cli::kSeedFlag);
  EXPECT_EQ(errorOf([&] { parseBake({"--seed", "3"}, walkthrough); }), "unknown option --seed (see --help)");
  const cli::BakeFlags f = parseBake({"--rays", "64", "--jobs", "2"}, walkthrough);
  EXPECT_EQ(f.given, unsigned(cli::kRaysFlag | cli::kJobsFlag));
  const std::string help = cli::bakeFlagsHelp(walkthrough);
  EXPECT_NE(help.find("  --patches N          target patch count, 1..1000000 (default 1024)\n"), std::string::npos)
      << help;
  EXPECT_NE(help.find("\n                       none; the vertices blend"), std::string::npos) << help;
  EXPECT_EQ(help.find("--seed"), std::string::npos);
  EXPECT_EQ(help.find("--samples"), std::string::npos);
  EXPECT_NE(cli::bakeFlagsHelp().find("--seed N"), std::string::npos);
}

TEST(CliBakeFlagLists, ListsParseEachItemAsOneValue) {
  const cli::BakeFlagLists l =
      parseLists({"--patches", "1,1000000", "--rays", "16,1048576", "--bounces", "1,16,inf", "--compression",
                  "block8,none", "--drop-budget", "0,0.01", "--first-bounce", "separate,in-matrix", "--sender-samples",
                  "on,off", "--vertex-gather", "0,16,1023", "--patch-samples", "64", "--jobs", "3"});
  EXPECT_EQ(l.patches, (std::vector<uint32_t>{1, 1000000}));
  EXPECT_EQ(l.rays, (std::vector<uint32_t>{16, 1048576}));
  EXPECT_EQ(l.bounces, (std::vector<int>{1, 16, bake::kInfiniteBounces}));
  EXPECT_EQ(l.compressions, (std::vector<bake::Compression>{bake::Compression::Block8, bake::Compression::None}));
  EXPECT_EQ(l.dropBudgets, (std::vector<float>{0.0f, 0.01f}));
  EXPECT_EQ(l.firstBounces, (std::vector<bake::FirstBounce>{bake::FirstBounce::Separate, bake::FirstBounce::InMatrix}));
  EXPECT_EQ(l.senderSamples, (std::vector<bool>{true, false}));
  EXPECT_EQ(l.vertexGather, (std::vector<uint32_t>{0, 16, 1023}));
  EXPECT_EQ(l.patchSamples, 64u);
  EXPECT_EQ(l.jobs, 3u);
}

TEST(CliBakeFlagLists, TheBenchDefaults) {
  const cli::BakeFlagLists l = parseLists({});
  EXPECT_TRUE(l.patches.empty() && l.rays.empty() && l.bounces.empty());  // the bench's choice per scene
  EXPECT_EQ(l.compressions, (std::vector<bake::Compression>{bake::Compression::Block16, bake::Compression::None}));
  EXPECT_EQ(l.dropBudgets, (std::vector<float>{0.0f}));
  EXPECT_EQ(l.firstBounces, (std::vector<bake::FirstBounce>{bake::FirstBounce::Auto}));
  EXPECT_EQ(l.senderSamples, (std::vector<bool>{true}));
  EXPECT_EQ(l.vertexGather, (std::vector<uint32_t>{0}));
  EXPECT_EQ(l.patchSamples, 8u);
  EXPECT_EQ(l.jobs, 0u);
}

TEST(CliBakeFlagLists, AnItemOutOfRangeIsNamed) {
  EXPECT_EQ(listError({"--patches", "256,1000001"}), "--patches 1000001: expected a number in 1..1000000");
  EXPECT_EQ(listError({"--rays", "64,15"}), "--rays 15: expected a number in 16..1048576");
  EXPECT_EQ(listError({"--rays", "64,"}), "--rays : expected a number in 16..1048576");
  EXPECT_EQ(listError({"--bounces", "0,inf"}), "--bounces 0: expected a number in 1..16");
  EXPECT_EQ(listError({"--compression", "block8,zip"}), "--compression zip: use block16, block8 or none");
  EXPECT_EQ(listError({"--drop-budget", "0,0.06"}),
            "--drop-budget 0.06: expected a fraction of a receiver's light in 0..0.05 (0: keep every block)");
  EXPECT_EQ(listError({"--first-bounce", "auto,sideways"}),
            "--first-bounce: first bounce 'sideways': expected auto, separate or in-matrix");
  EXPECT_EQ(listError({"--sender-samples", "on,maybe"}), "--sender-samples: 'maybe' is not on or off");
  EXPECT_EQ(listError({"--vertex-gather", "0,15"}), "--vertex-gather 15: 0 (none) or 16..1023 rays per vertex");
  EXPECT_EQ(listError({"--patch-samples", "65"}), "--patch-samples 65: expected a number in 1..64");
  EXPECT_EQ(listError({"--patch-samples", "8,16"}), "--patch-samples 8,16: expected a number in 1..64");
  EXPECT_EQ(listError({"--jobs", "0"}), "--jobs 0: expected a number in 1..1024");
  EXPECT_EQ(listError({"--patches"}), "--patches: missing value");
  EXPECT_EQ(listError({"--patch-size", "1"}), "unknown option --patch-size (see --help)");
}
