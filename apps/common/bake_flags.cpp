#include "apps/common/bake_flags.h"

#include <algorithm>
#include <charconv>
#include <cmath>

#include "apps/common/cli.h"
#include "engine/error.h"

namespace bounce::cli {

uint32_t patchCount(const std::string& flag, const std::string& text) {
  return number<uint32_t>(flag, text, 1, 1000000);
}

float patchSize(const std::string& flag, const std::string& text) {
  float size = 0;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, size);
  if (ec != std::errc() || ptr != end || !std::isfinite(size) || !(size > 0))
    throw Error(flag + " " + text + ": expected a size > 0 in scene units");
  return size;
}

uint32_t raysPerPatch(const std::string& flag, const std::string& text) {
  return number<uint32_t>(flag, text, 16, 1u << 20);
}

uint32_t samplesPerPatch(const std::string& flag, const std::string& text) {
  return number<uint32_t>(flag, text, 1, 64);
}

uint32_t vertexGatherRays(const std::string& flag, const std::string& text) {
  const uint32_t rays = number<uint32_t>(flag, text, 0, bake::kMaxVertexGatherRays);
  if (rays != 0 && rays < bake::kMinVertexGatherRays)
    throw Error(flag + " " + text + ": 0 (none) or " + std::to_string(bake::kMinVertexGatherRays) + ".." +
                std::to_string(bake::kMaxVertexGatherRays) + " rays per vertex");
  return rays;
}

int bounces(const std::string& flag, const std::string& text) {
  return text == "inf" ? bake::kInfiniteBounces : number<int>(flag, text, 1, bake::kMaxBounces);
}

bake::Compression compression(const std::string& flag, const std::string& text) {
  try {
    return bake::parseCompression(text);
  } catch (const Error&) {
    throw Error(flag + " " + text + ": use block16, block8 or none");
  }
}

float dropBudget(const std::string& flag, const std::string& text) {
  float value = -1;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, value);
  if (ec != std::errc() || ptr != end || !bake::validDropBudget(value))
    throw Error(flag + " " + text + ": expected a fraction of a receiver's light in 0.." +
                std::to_string(bake::kMaxDropBudget).substr(0, 4) + " (0: keep every block)");
  return value;
}

bake::FirstBounce firstBounce(const std::string& flag, const std::string& text) {
  try {
    return bake::parseFirstBounce(text);
  } catch (const Error& e) {
    throw Error(flag + ": " + e.what());
  }
}

bool onOff(const std::string& flag, const std::string& text) {
  if (text != "on" && text != "off") throw Error(flag + ": '" + text + "' is not on or off");
  return text == "on";
}

uint32_t seed(const std::string& flag, const std::string& text) {
  return number<uint32_t>(flag, text, 0, 0xffffffffu);
}

unsigned jobs(const std::string& flag, const std::string& text) { return number<unsigned>(flag, text, 1, 1024); }

namespace {

using Text = const std::string&;

// One shared flag: what it sets in the bake parameters and its usage lines ('\n' between
// lines). A table, one row per flag: a new shared flag is a new row.
struct SharedFlag {
  BakeFlag bit;
  const char* name;
  const char* argument;
  const char* help;
  void (*take)(Text flag, Text text, bake::BakeParams& p);
};

const SharedFlag kSharedFlags[] = {
    {kPatchesFlag, "--patches", "N", "target patch count, 1..1000000 (default 1024)",
     [](Text f, Text t, bake::BakeParams& p) { p.patches.targetCount = patchCount(f, t); }},
    {kPatchSizeFlag, "--patch-size", "S", "patch size in scene units instead of a count",
     [](Text f, Text t, bake::BakeParams& p) { p.patches.patchSize = patchSize(f, t); }},
    {kRaysFlag, "--rays", "R", "form-factor rays per patch, 16..1048576 (default 1024)",
     [](Text f, Text t, bake::BakeParams& p) { p.formFactors.raysPerPatch = raysPerPatch(f, t); }},
    {kSamplesFlag, "--samples", "S", "light-injection points per patch, 1..64 (default 8)",
     [](Text f, Text t, bake::BakeParams& p) { p.patches.samplesPerPatch = samplesPerPatch(f, t); }},
    {kVertexGatherFlag, "--vertex-gather", "R",
     "rays per render vertex of the vertex gather, 16..1023, or 0 (default:\n"
     "none; the vertices blend the patches' irradiance)",
     [](Text f, Text t, bake::BakeParams& p) { p.vertexGather.rays = vertexGatherRays(f, t); }},
    {kBouncesFlag, "--bounces", "K|inf", "bounces in the matrix, 1..16 or inf (default inf)",
     [](Text f, Text t, bake::BakeParams& p) { p.bounces = bounces(f, t); }},
    {kCompressionFlag, "--compression", "C", "matrix storage: block16 (default), block8 or none (dense fp32)",
     [](Text f, Text t, bake::BakeParams& p) { p.compression = compression(f, t); }},
    {kDropBudgetFlag, "--drop-budget", "F",
     "largest share of a patch's light that dropped near-empty blocks may\n"
     "carry, 0..0.05 (default 0: every block is kept; docs/radiosity.md)",
     [](Text f, Text t, bake::BakeParams& p) { p.dropBudget = dropBudget(f, t); }},
    {kFirstBounceFlag, "--first-bounce", "M",
     "auto (default), separate or in-matrix: whether the compressed matrix\n"
     "leaves the first bounce to an exact gather over F's non-zeros (auto:\n"
     "where they weigh at most a quarter of the blocks; docs/radiosity.md)",
     [](Text f, Text t, bake::BakeParams& p) { p.firstBounce = firstBounce(f, t); }},
    {kSenderSamplesFlag, "--sender-samples", "S",
     "on (default) or off: where the first bounce is outside the matrix,\n"
     "gather it over the senders' injection samples or their patches' mean",
     [](Text f, Text t, bake::BakeParams& p) { p.senderSamples = onOff(f, t); }},
    {kSeedFlag, "--seed", "N", "random seed of the form-factor rays (default 1)",
     [](Text f, Text t, bake::BakeParams& p) { p.formFactors.seed = seed(f, t); }},
    {kJobsFlag, "--jobs", "N", "bake threads, 1..1024 (default: all cores)",
     [](Text f, Text t, bake::BakeParams& p) { p.formFactors.jobs = jobs(f, t); }},
};

}  // namespace

bool parseBakeFlag(Args& args, BakeFlags& flags, unsigned accepted) {
  for (const SharedFlag& f : kSharedFlags)
    if ((accepted & f.bit) && args.is(f.name)) {
      const std::string& text = args.value();
      f.take(args.flag(), text, flags.params);
      flags.given |= f.bit;
      return true;
    }
  return false;
}

bake::BakeParams bakeParams(const BakeFlags& flags) {
  if ((flags.given & kPatchesFlag) && (flags.given & kPatchSizeFlag))
    throw Error("--patches and --patch-size: give one of them");
  bake::BakeParams p = flags.params;
  p.vertexGather.seed = p.formFactors.seed;
  return p;
}

bake::BakeParams parseWithBakeFlags(const std::vector<std::string>& args, unsigned accepted,
                                    const std::function<bool(Args&)>& take) {
  BakeFlags flags;
  parseFlags(args, [&](Args& a) { return parseBakeFlag(a, flags, accepted) || take(a); });
  return bakeParams(flags);
}

std::string bakeFlagsHelp(unsigned accepted) {
  constexpr size_t kColumn = 21;  // where the help starts, after "  "
  std::string out;
  for (const SharedFlag& f : kSharedFlags) {
    if (!(accepted & f.bit)) continue;
    std::string head = std::string(f.name) + " " + f.argument;
    head.resize(std::max(kColumn, head.size() + 1), ' ');
    out += "  " + head;
    for (const char* c = f.help; *c; ++c) out += *c == '\n' ? "\n  " + std::string(kColumn, ' ') : std::string(1, *c);
    out += "\n";
  }
  return out;
}

bool parseBakeFlagList(Args& args, BakeFlagLists& lists) {
  if (args.is("--patches")) lists.patches = args.list(patchCount);
  else if (args.is("--rays")) lists.rays = args.list(raysPerPatch);
  else if (args.is("--bounces")) lists.bounces = args.list(bounces);
  else if (args.is("--compression")) lists.compressions = args.list(compression);
  else if (args.is("--drop-budget")) lists.dropBudgets = args.list(dropBudget);
  else if (args.is("--first-bounce")) lists.firstBounces = args.list(firstBounce);
  else if (args.is("--sender-samples")) lists.senderSamples = args.list(onOff);
  else if (args.is("--vertex-gather")) lists.vertexGather = args.list(vertexGatherRays);
  else if (args.is("--patch-samples")) lists.patchSamples = args.value(samplesPerPatch);
  else if (args.is("--jobs")) lists.jobs = args.value(jobs);
  else return false;
  return true;
}

}  // namespace bounce::cli
