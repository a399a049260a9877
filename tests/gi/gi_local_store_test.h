#pragma once
// What the patch-store tests share (tests/gi/gi_local_store*.cpp): one Cornell Box store baked
// out of core in chunks of 64 patches, the global bake's patches, F and sender rows made with the
// same options, byte access to files, and a temporary directory per test.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>

#include "engine/bake/bake_file.h"
#include "engine/bake/form_factors.h"
#include "engine/bake/patches.h"
#include "engine/bake/refine.h"
#include "engine/error.h"
#include "engine/local/patch_store.h"
#include "engine/local/store_bake.h"

namespace bounce::local {

namespace fs = std::filesystem;

inline StoreParams cornellParams() {
  StoreParams p;
  p.patches.targetCount = 300;
  p.patches.samplesPerPatch = 4;
  p.formFactors.raysPerPatch = 256;
  p.formFactors.seed = 11;
  return p;
}
constexpr uint32_t kTestPatchesPerChunk = 64;

// The global bake of the same scene and options: what every store row must equal.
struct GlobalBake {
  scene::Scene source, render;
  uint64_t sceneHash = 0;
  bake::PatchSet patches;
  bake::SparseMatrix formFactors, sender;
};

inline const GlobalBake& cornellGlobal() {
  static const std::unique_ptr<GlobalBake> g = [] {
    auto b = std::make_unique<GlobalBake>();
    b->source = scene::loadScene(scene::builtinCornellBoxPath());
    b->sceneHash = scene::hashScene(b->source);
    const StoreParams p = cornellParams();
    const float size = bake::patchSizeForCount(b->source, p.patches.targetCount);
    b->render = bake::refineScene(b->source, size);
    b->patches = bake::buildPatches(b->render, size, p.patches);
    b->formFactors = bake::computeFormFactors(b->render, b->patches, p.formFactors);
    b->sender = bake::computeSenderSampleFormFactors(b->render, b->patches, p.formFactors);
    return b;
  }();
  return *g;
}

inline std::vector<uint8_t> readBytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

inline void writeBytes(const fs::path& path, const std::vector<uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
}

template <class T>
T get(const std::vector<uint8_t>& bytes, size_t offset) {
  T v;
  std::memcpy(&v, bytes.data() + offset, sizeof v);  // the tests run on little-endian hosts
  return v;
}
template <class T>
void put(std::vector<uint8_t>& bytes, size_t offset, T v) {
  std::memcpy(bytes.data() + offset, &v, sizeof v);
}

// Recomputes the header's checksum, as a writer with a bug (or a forger) would.
inline void resealHeader(std::vector<uint8_t>& bytes) {
  put<uint64_t>(bytes, kStoreHeaderChecksumOffset, 0);
  put<uint64_t>(bytes, kStoreHeaderChecksumOffset, bake::bakeChecksum(bytes.data(), kStoreHeaderBytes));
}

class StoreTest : public ::testing::Test {
 protected:
  // The Cornell Box store, baked once for the whole test program (into its own folder).
  static const fs::path& cornellStore() {
    static const fs::path path = [] {
      const fs::path dir = fs::temp_directory_path() / ("bounce-gi-local-store-" + std::to_string(::getpid()));
      fs::create_directories(dir);
      const fs::path file = dir / "cornell-box.bounce-store";
      StoreBakeOptions o;
      o.patchesPerChunk = kTestPatchesPerChunk;
      bakeStore(cornellGlobal().source, cornellParams(), file, o);
      return file;
    }();
    return path;
  }
  static void TearDownTestSuite() {
    std::error_code ec;
    fs::remove_all(fs::temp_directory_path() / ("bounce-gi-local-store-" + std::to_string(::getpid())), ec);
  }

  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("bounce-gi-local-store-" + std::to_string(::getpid()) + "-" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }

  static StoreOpenResult openStore(const fs::path& path, const StoreParams& params = cornellParams()) {
    return PatchStore::open(path, cornellGlobal().sceneHash, params);
  }

  // Expects `state` with a message naming the file (and `what` when given).
  static void expectState(const fs::path& file, StoreState state, const std::string& what,
                          const StoreParams& params = cornellParams()) {
    const StoreOpenResult r = openStore(file, params);
    EXPECT_EQ(r.state, state) << r.message;
    EXPECT_FALSE(r.store);
    const char* word = state == StoreState::Corrupt ? ": corrupt (" : state == StoreState::Stale ? ": stale (" : ": ";
    EXPECT_NE(r.message.find(file.string() + word), std::string::npos) << r.message;
    EXPECT_NE(r.message.find(what), std::string::npos) << r.message;
  }

  fs::path dir_;
};

}  // namespace bounce::local
