#pragma once
// The bake flags that the bake, walkthrough and bench apps share: --patches --patch-size
// --rays --samples --vertex-gather --bounces --compression --drop-budget --first-bounce
// --sender-samples --seed --jobs. Each flag's range, message and help line are written once,
// here: the parser of one value (patchCount, raysPerPatch, ...), and the table in
// bake_flags.cpp that ties a flag to its parser, its bake::BakeParams field and its help.
// The bake app and the walkthrough take one value per flag (BakeFlags); the bench takes
// comma-separated lists of most of them and sweeps them (BakeFlagLists).
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "apps/common/args.h"
#include "engine/bake/bake.h"

namespace bounce::cli {

// One value of a shared flag: `text` parsed, or bounce::Error "<flag> <text>: <what is wrong>".
uint32_t patchCount(const std::string& flag, const std::string& text);        // 1..1000000
float patchSize(const std::string& flag, const std::string& text);            // > 0, scene units
uint32_t raysPerPatch(const std::string& flag, const std::string& text);      // 16..1048576
uint32_t samplesPerPatch(const std::string& flag, const std::string& text);   // light injection, 1..64
uint32_t vertexGatherRays(const std::string& flag, const std::string& text);  // 0 (none) or 16..1023
int bounces(const std::string& flag, const std::string& text);                // 1..16 or inf
bake::Compression compression(const std::string& flag, const std::string& text);  // block16 block8 none
float dropBudget(const std::string& flag, const std::string& text);           // 0..0.05
bake::FirstBounce firstBounce(const std::string& flag, const std::string& text);  // auto separate in-matrix
bool onOff(const std::string& flag, const std::string& text);                 // on | off
uint32_t seed(const std::string& flag, const std::string& text);              // 0..2^32-1
unsigned jobs(const std::string& flag, const std::string& text);              // threads, 1..1024

// The shared flags as bits, to say which an app takes (the walkthrough has no --seed, and its
// --samples is its temporal method's).
enum BakeFlag : unsigned {
  kPatchesFlag = 1u << 0, kPatchSizeFlag = 1u << 1, kRaysFlag = 1u << 2, kSamplesFlag = 1u << 3,
  kVertexGatherFlag = 1u << 4, kBouncesFlag = 1u << 5, kCompressionFlag = 1u << 6, kDropBudgetFlag = 1u << 7,
  kFirstBounceFlag = 1u << 8, kSenderSamplesFlag = 1u << 9, kSeedFlag = 1u << 10, kJobsFlag = 1u << 11,
};
constexpr unsigned kAllBakeFlags = (1u << 12) - 1;

// One value per flag, as the bake parameters they set.
struct BakeFlags {
  // BakeParams{}'s defaults: the bake app's and the walkthrough's, so that the walkthrough
  // loads the file `bake` writes without options.
  bake::BakeParams params;
  unsigned given = 0;  // BakeFlag bits of the flags seen
};

// When the cursor's flag is one of the shared flags in `accepted`: takes its value into
// `flags` and returns true; otherwise false (the flag is the caller's).
bool parseBakeFlag(Args& args, BakeFlags& flags, unsigned accepted = kAllBakeFlags);

// The parameters the flags ask for, after the parse loop: the vertex gather's rays use the
// form factors' seed. Throws bounce::Error for --patches with --patch-size.
bake::BakeParams bakeParams(const BakeFlags& flags);

// The parse loop (args.h, parseFlags) of an app that takes the shared flags in `accepted`:
// those go into the returned parameters (bakeParams), every other flag to take(a).
bake::BakeParams parseWithBakeFlags(const std::vector<std::string>& args, unsigned accepted,
                                    const std::function<bool(Args&)>& take);

// The usage lines of the flags in `accepted`, in a fixed order (for an app's --help).
std::string bakeFlagsHelp(unsigned accepted = kAllBakeFlags);

// The bench's sweep: each list item is parsed as one value of the flag is. Empty patches,
// rays and bounces: the bench chooses per scene (and for --quick).
struct BakeFlagLists {
  std::vector<uint32_t> patches;   // --patches: target patch counts
  std::vector<uint32_t> rays;      // --rays: rays per patch
  std::vector<int> bounces;        // --bounces: K, bake::kInfiniteBounces = inf
  // --compression: block16 and the dense matrix it is measured against.
  std::vector<bake::Compression> compressions = {bake::Compression::Block16, bake::Compression::None};
  // --drop-budget, --first-bounce, --sender-samples: of the block formats; the first value
  // of each feeds the summaries.
  std::vector<float> dropBudgets = {float(bake::kDefaultDropBudget)};
  std::vector<bake::FirstBounce> firstBounces = {bake::FirstBounce::Auto};
  std::vector<bool> senderSamples = {true};
  std::vector<uint32_t> vertexGather = {0};  // --vertex-gather: rays per vertex; 0: the patch blend
  // One value each: --patch-samples (light-injection samples per patch, also the sender
  // samples) and --jobs (0: all cores).
  uint32_t patchSamples = bake::PatchOptions{}.samplesPerPatch;
  unsigned jobs = 0;
};

// As parseBakeFlag, for the lists (--patch-samples: the injection samples' one value).
bool parseBakeFlagList(Args& args, BakeFlagLists& lists);

}  // namespace bounce::cli
