// The patch store under damage: every header byte, truncation at many lengths, the table and the
// resident section are checked at open (Corrupt, naming the file); a damaged chunk fails only
// its own patches' reads, naming the chunk and its patches; another scene, other parameters or
// another version is Stale.
#include <thread>

#include "tests/gi/gi_local_store_test.h"

namespace bounce::local {
namespace {

// Where the sections of the Cornell store lie (the layout of patch_store.h).
struct Layout {
  uint64_t resident, vertices, firstChunk, table;
};
Layout layoutOf(const std::vector<uint8_t>& bytes) {
  const uint32_t N = get<uint32_t>(bytes, 56), V = get<uint32_t>(bytes, 68);
  return {kStoreHeaderBytes, kStoreHeaderBytes + 40ull * N, kStoreHeaderBytes + 40ull * N + 32ull * V,
          get<uint64_t>(bytes, 112)};
}

TEST_F(StoreTest, MissingIsMissing) {
  const StoreOpenResult r = openStore(dir_ / "none.bounce-store");
  EXPECT_EQ(r.state, StoreState::Missing);
  EXPECT_EQ(r.message, (dir_ / "none.bounce-store").string() + ": not found");
  expectState(dir_, StoreState::Corrupt, "not a regular file");
}

TEST_F(StoreTest, EveryHeaderByteIsChecked) {
  const std::vector<uint8_t> good = readBytes(cornellStore());
  const fs::path file = dir_ / "header.bounce-store";
  for (size_t i = 0; i < kStoreHeaderBytes; ++i)
    for (uint8_t flip : {uint8_t(0x01), uint8_t(0x80)}) {
      std::vector<uint8_t> bad = good;
      bad[i] ^= flip;
      writeBytes(file, bad);
      SCOPED_TRACE("header byte " + std::to_string(i));
      expectState(file, StoreState::Corrupt, i < 8 ? "magic" : "");
    }
}

TEST_F(StoreTest, TruncationAtManyLengths) {
  const std::vector<uint8_t> good = readBytes(cornellStore());
  const Layout l = layoutOf(good);
  const fs::path file = dir_ / "truncated.bounce-store";
  for (uint64_t length : {uint64_t(0), uint64_t(1), uint64_t(7), uint64_t(8), uint64_t(23), uint64_t(24),
                          uint64_t(100), uint64_t(kStoreHeaderBytes), l.resident + 40 * 7 + 3, l.vertices + 32,
                          l.firstChunk, l.firstChunk + (l.table - l.firstChunk) / 2, l.table, l.table + 47,
                          uint64_t(good.size() - 1)}) {
    writeBytes(file, {good.begin(), good.begin() + length});
    SCOPED_TRACE("length " + std::to_string(length));
    expectState(file, StoreState::Corrupt, length == 0 ? "empty" : length < kStoreHeaderBytes ? "header" : "truncated");
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  writeBytes(file, longer);
  expectState(file, StoreState::Corrupt, "1 bytes after the chunk table");
}

TEST_F(StoreTest, TableAndResidentDamageIsCorrupt) {
  const std::vector<uint8_t> good = readBytes(cornellStore());
  const Layout l = layoutOf(good);
  const fs::path file = dir_ / "table.bounce-store";
  for (uint64_t at : {l.table, l.table + 2 * kChunkEntryBytes + 17, uint64_t(good.size() - 1)}) {
    std::vector<uint8_t> bad = good;
    bad[at] ^= 0x10;
    writeBytes(file, bad);
    expectState(file, StoreState::Corrupt, "chunk table checksum mismatch");
  }
  for (uint64_t at : {l.resident, l.resident + 40 * 100 + 13, l.vertices - 1}) {
    std::vector<uint8_t> bad = good;
    bad[at] ^= 0x04;
    writeBytes(file, bad);
    expectState(file, StoreState::Corrupt, "resident section checksum mismatch");
  }
}

// A table entry out of range, with every checksum recomputed (a buggy writer or a forger): the
// entry's checks, not the checksum, must find it.
TEST_F(StoreTest, ForgedTableEntriesAreOutOfRange) {
  const std::vector<uint8_t> good = readBytes(cornellStore());
  const Layout l = layoutOf(good);
  const uint32_t chunks = get<uint32_t>(good, 60);
  const fs::path file = dir_ / "forged.bounce-store";
  auto forge = [&](size_t field, uint64_t value, bool wide) {
    std::vector<uint8_t> bad = good;
    const size_t at = l.table + 2 * kChunkEntryBytes + field;
    if (wide) put<uint64_t>(bad, at, value);
    else put<uint32_t>(bad, at, uint32_t(value));
    put<uint64_t>(bad, 120, bake::bakeChecksum(bad.data() + l.table, chunks * kChunkEntryBytes));
    resealHeader(bad);
    writeBytes(file, bad);
  };
  const uint64_t offset = get<uint64_t>(good, l.table + 2 * kChunkEntryBytes);
  forge(0, offset + 8, true);
  expectState(file, StoreState::Corrupt, "chunk table entry 2: bytes");
  forge(0, ~uint64_t(0) - 4, true);
  expectState(file, StoreState::Corrupt, "chunk table entry 2: bytes");
  forge(8, 1ull << 40, true);
  expectState(file, StoreState::Corrupt, "chunk table entry 2: bytes");
  forge(24, get<uint64_t>(good, l.table + 2 * kChunkEntryBytes + 24) + 1, true);
  expectState(file, StoreState::Corrupt, "chunk table entry 2: bytes");
  forge(24, 1ull << 60, true);
  expectState(file, StoreState::Corrupt, "chunk table entry 2: more non-zeros");
  forge(40, 0, false);
  expectState(file, StoreState::Corrupt, "chunk table entry 2: patches 0+");
}

TEST_F(StoreTest, ADamagedChunkFailsOnlyItsOwnReads) {
  std::vector<uint8_t> bytes = readBytes(cornellStore());
  const Layout l = layoutOf(bytes);
  const uint64_t offset = get<uint64_t>(bytes, l.table + 2 * kChunkEntryBytes);
  const uint64_t size = get<uint64_t>(bytes, l.table + 2 * kChunkEntryBytes + 8);
  bytes[offset + size / 2] ^= 0x20;
  const fs::path file = dir_ / "chunk.bounce-store";
  writeBytes(file, bytes);
  StoreOpenResult r = openStore(file);
  ASSERT_EQ(r.state, StoreState::Ok) << r.message;  // the header and the table are fine
  const PatchStore& s = *r.store;
  const std::string want = file.string() + ": chunk 2 (patches 128..191): checksum mismatch";
  for (int attempt = 0; attempt < 2; ++attempt)  // the same error every time
    for (uint32_t i : {128u, 150u, 191u}) {
      try {
        s.formFactorRow(i);
        ADD_FAILURE() << "patch " << i << " of the damaged chunk was read";
      } catch (const Error& e) {
        EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
      }
      EXPECT_THROW(s.patch(i), Error);
      EXPECT_THROW(s.samples(i), Error);
      EXPECT_THROW(s.senderRow(i), Error);
    }
  const GlobalBake& g = cornellGlobal();
  for (uint32_t i : {0u, 127u, 192u, s.patchCount() - 1}) {
    EXPECT_EQ(s.formFactorRow(i).size(), g.formFactors.rowStart[i + 1] - g.formFactors.rowStart[i]);
    EXPECT_EQ(s.patch(i).emission, g.patches.patches[i].emission);
  }
  EXPECT_NE(s.checkAll().find(want), std::string::npos) << s.checkAll();
  EXPECT_EQ(s.summaries()[150].centre, g.patches.patches[150].centre);  // resident: still there
  EXPECT_EQ(s.vertexWeights().size(), g.patches.vertexWeights.size());
  // Several threads meeting the damaged chunk first: every one gets the error.
  StoreOpenResult fresh = openStore(file);
  ASSERT_EQ(fresh.state, StoreState::Ok);
  std::atomic<int> errors{0};
  std::vector<std::thread> threads;
  for (int t = 0; t < 6; ++t)
    threads.emplace_back([&] {
      try {
        fresh.store->senderRow(140);
      } catch (const Error& e) {
        if (std::string(e.what()).find(want) != std::string::npos) ++errors;
      }
    });
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(errors.load(), 6);
}

// A chunk whose checksum was recomputed over bad content: the content checks name the problem.
TEST_F(StoreTest, ForgedChunkContentIsFound) {
  const std::vector<uint8_t> good = readBytes(cornellStore());
  const Layout l = layoutOf(good);
  const uint32_t chunks = get<uint32_t>(good, 60), S = cornellParams().patches.samplesPerPatch;
  const fs::path file = dir_ / "content.bounce-store";
  const uint64_t entry = l.table + kChunkEntryBytes;  // chunk 1
  const uint64_t offset = get<uint64_t>(good, entry), size = get<uint64_t>(good, entry + 8);
  const uint64_t f = get<uint64_t>(good, entry + 24);
  const uint32_t n = get<uint32_t>(good, entry + 44);
  const uint64_t fStarts = offset + 16ull * n + 24ull * n * S, fColumns = fStarts + 8ull * (n + 1);
  auto forge = [&](uint64_t at, uint32_t word) {
    std::vector<uint8_t> bad = good;
    put<uint32_t>(bad, at, word);
    put<uint64_t>(bad, entry + 16, bake::bakeChecksum(bad.data() + offset, size));
    put<uint64_t>(bad, 120, bake::bakeChecksum(bad.data() + l.table, chunks * kChunkEntryBytes));
    resealHeader(bad);
    writeBytes(file, bad);
    StoreOpenResult r = openStore(file);
    EXPECT_EQ(r.state, StoreState::Ok) << r.message;
    return r.store ? r.store->checkAll() : std::string("not opened");
  };
  const struct {
    uint64_t at;
    uint32_t word;
    const char* problem;
  } cases[] = {
      {fColumns, 1u << 30, "form-factor row 0 has column 1073741824 out of order or range"},
      {fColumns + 4 * f, 0x7fc00000u, "form-factor row 0 has value nan"},
      {fStarts + 4, 0xffffff00u, "form-factor row starts decrease at row 1"},
      {offset, 0xff800000u, "patch 64 has an invalid emission"},  // -inf
  };
  for (const auto& c : cases) {
    const std::string m = forge(c.at, c.word);
    EXPECT_NE(m.find(std::string(": chunk 1 (patches 64..127): ") + c.problem), std::string::npos) << m;
  }
}

TEST_F(StoreTest, DamagedVertexWeightsFailOnlyTheirAccess) {
  std::vector<uint8_t> bytes = readBytes(cornellStore());
  const Layout l = layoutOf(bytes);
  bytes[l.vertices + 32 * 5 + 2] ^= 0x01;
  const fs::path file = dir_ / "vertices.bounce-store";
  writeBytes(file, bytes);
  StoreOpenResult r = openStore(file);
  ASSERT_EQ(r.state, StoreState::Ok) << r.message;
  try {
    r.store->vertexWeights();
    ADD_FAILURE() << "damaged vertex weights were read";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ": vertex weights: checksum mismatch"), std::string::npos)
        << e.what();
  }
  EXPECT_EQ(r.store->formFactorRow(3).size(),
            cornellGlobal().formFactors.rowStart[4] - cornellGlobal().formFactors.rowStart[3]);
  EXPECT_NE(r.store->checkAll().find("vertex weights"), std::string::npos);
}

TEST_F(StoreTest, AnotherSceneParametersOrVersionIsStale) {
  const fs::path& file = cornellStore();
  const StoreOpenResult other = PatchStore::open(file, cornellGlobal().sceneHash ^ 1, cornellParams());
  EXPECT_EQ(other.state, StoreState::Stale);
  EXPECT_NE(other.message.find(file.string() + ": stale (made for another scene: hash"), std::string::npos)
      << other.message;
  const struct {
    void (*change)(StoreParams&);
    const char* differs;
  } cases[] = {
      {[](StoreParams& p) { p.formFactors.raysPerPatch = 512; }, "made for 256 rays per patch, 512 asked"},
      {[](StoreParams& p) { p.formFactors.seed = 12; }, "made for seed 11, 12 asked"},
      {[](StoreParams& p) { p.patches.samplesPerPatch = 8; }, "made for 4 samples per patch, 8 asked"},
      {[](StoreParams& p) { p.patches.targetCount = 301; }, "made for 300 patches, 301 patches asked"},
      {[](StoreParams& p) { p.patches.patchSize = 25; }, "made for 300 patches, patch size 25 asked"},
  };
  StoreParams p;
  for (const auto& c : cases) {
    p = cornellParams();
    c.change(p);
    expectState(file, StoreState::Stale, c.differs, p);
  }
  p = cornellParams();
  p.formFactors.jobs = 3;  // not part of the identity
  EXPECT_EQ(openStore(file, p).state, StoreState::Ok);

  std::vector<uint8_t> bytes = readBytes(file);
  put<uint32_t>(bytes, 8, kStoreVersion + 1);
  resealHeader(bytes);
  const fs::path newer = dir_ / "newer.bounce-store";
  writeBytes(newer, bytes);
  expectState(newer, StoreState::Stale, "patch store format version 2, this build reads version 1");
}

}  // namespace
}  // namespace bounce::local
