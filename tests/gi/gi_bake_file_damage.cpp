// The bake file under damage: every kind of corruption, truncation or inconsistency is
// reported (naming the file) instead of trusted, crashed on or allocated for; failed writes
// leave nothing behind; the checksum sees every bit.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "tests/gi/bake_file_test.h"

namespace bounce::bake {
namespace {

TEST_F(BakeFileTest, EveryHeaderByteIsChecked) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "header.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  for (size_t i = 0; i < kBakeHeaderBytes; ++i)
    for (uint8_t flip : {uint8_t(0x01), uint8_t(0x80)}) {
      std::vector<uint8_t> bad = good;
      bad[i] ^= flip;
      writeBytes(file, bad);
      SCOPED_TRACE("header byte " + std::to_string(i));
      expectCorrupt(file, b, i < 8 ? "magic" : "");
    }
}

TEST_F(BakeFileTest, PayloadDamageFailsTheChecksum) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "payload.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  const size_t payload = good.size() - kBakeHeaderBytes;
  ASSERT_GT(payload, 1000u);
  for (size_t k = 0; k <= 64; ++k) {
    const size_t i = kBakeHeaderBytes + std::min(payload - 1, k * payload / 64);
    std::vector<uint8_t> bad = good;
    bad[i] ^= uint8_t(1u << (k % 8));
    writeBytes(file, bad);
    SCOPED_TRACE("file byte " + std::to_string(i));
    expectCorrupt(file, b, "checksum");
  }
  // Two words swapped (same bytes, other order) is damage too.
  std::vector<uint8_t> swapped = good;
  std::swap_ranges(swapped.begin() + kBakeHeaderBytes, swapped.begin() + kBakeHeaderBytes + 8,
                   swapped.begin() + kBakeHeaderBytes + 64);
  writeBytes(file, swapped);
  expectCorrupt(file, b, "checksum");
}

TEST_F(BakeFileTest, TruncationAtAnyLength) {
  const Bake b = syntheticBake(Compression::None);
  const fs::path file = dir_ / "truncated.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  for (size_t length : {size_t(0), size_t(1), size_t(7), size_t(8), size_t(12), size_t(23), size_t(24), size_t(40),
                        size_t(79), size_t(80), size_t(81), size_t(88), good.size() / 2, good.size() - 9,
                        good.size() - 1}) {
    writeBytes(file, {good.begin(), good.begin() + length});
    SCOPED_TRACE("length " + std::to_string(length));
    expectCorrupt(file, b, length == 0 ? "empty" : length < kBakeHeaderBytes ? "header" : "truncated");
  }
  std::vector<uint8_t> longer = good;
  longer.push_back(0);
  writeBytes(file, longer);
  expectCorrupt(file, b, "1 bytes after the payload");
}

TEST_F(BakeFileTest, HugeCountsAreRejectedBeforeAllocating) {
  const Bake b = syntheticBake(Compression::Block16);
  const Offsets o = offsetsOf(b);
  const fs::path file = dir_ / "huge.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  ASSERT_EQ(good[o.patchCount], b.patches.size());  // the offsets match the writer's layout
  ASSERT_EQ(good[o.triangleCount], b.patches.triangles.size());
  struct Case {
    size_t offset;
    uint64_t count;
    const char* what;
  };
  for (const Case& c : {Case{o.patchCount, 1ull << 60, "patches: 1152921504606846976 elements"},
                        Case{o.patchCount, ~0ull, "patches: "},
                        Case{o.triangleCount, 1ull << 35, "patch triangles: 34359738368 elements"},
                        Case{o.vertexWeights, 3ull << 40, "vertex weights: "},
                        Case{o.rowStart, 1ull << 62, "form-factor row starts: "},
                        Case{o.blockData, 50ull << 30, "block data: "}}) {
    std::vector<uint8_t> bad = good;
    put<uint64_t>(bad, c.offset, c.count);
    writeBytes(file, bad);
    expectCorrupt(file, b, "checksum");  // as damaged, first
    reseal(bad);
    writeBytes(file, bad);
    SCOPED_TRACE(c.what);
    expectCorrupt(file, b, c.what);  // with a valid checksum: the count check, no allocation
  }
}

TEST_F(BakeFileTest, InconsistentContentWithAValidChecksum) {
  Bake b = syntheticBake(Compression::Block16);
  const Offsets o = offsetsOf(b);
  const fs::path file = dir_ / "inconsistent.bounce-bake";
  writeBakeFile(file, b);
  const std::vector<uint8_t> good = readBytes(file);
  const size_t n = b.patches.size();
  auto check = [&](auto mutate, const std::string& what) {
    std::vector<uint8_t> bad = good;
    mutate(bad);
    reseal(bad);
    writeBytes(file, bad);
    SCOPED_TRACE(what);
    expectCorrupt(file, b, what);
  };
  // rowStart[2] below rowStart[1]
  check([&](auto& v) { put<uint64_t>(v, o.rowStart + 8 + 2 * 8, 0); }, "rowStart decreases at 2");
  check([&](auto& v) { put<uint32_t>(v, o.columns + 8, uint32_t(n)); }, "column 37 out of range");
  check([&](auto& v) { put<uint32_t>(v, o.vertexWeights + 8 + 4, uint32_t(n + 5)); }, "weights patch 42 of 37");
  check([&](auto& v) { put<float>(v, o.vertexWeights + 8 + 16, NAN); }, "vertex 0 has weight nan");
  check([&](auto& v) { put<float>(v, o.patchCount + 8 + 12, INFINITY); }, "patch 0 has a non-finite value");
  check([&](auto& v) { put<uint32_t>(v, o.blockData + 8, 0x7c00u); }, "non-finite scale");
  // One block-row start beyond the stored blocks.
  const size_t blockRowStart = o.blockData - 8 - 4 * b.matrix.blockColumn.size() - 4 * b.matrix.blockRowStart.size();
  check([&](auto& v) { put<uint32_t>(v, blockRowStart + 4 * b.matrix.blockRows, 1000); }, "blockRowStart ends at 1000");
  // A block data count that fits the file but not the blocks: the later sections shift.
  check([&](auto& v) { put<uint64_t>(v, o.blockData, b.matrix.blockData.size() - 1); }, "");

  Bake dense = syntheticBake(Compression::None);
  writeBakeFile(file, dense);
  std::vector<uint8_t> bad = readBytes(file);
  put<float>(bad, offsetsOf(dense).dense + 8 + 100 * 4, NAN);
  reseal(bad);
  writeBytes(file, bad);
  expectCorrupt(file, dense, "dense matrix channel 0 has a non-finite value");
}

TEST_F(BakeFileTest, NotABakeFile) {
  const Bake b = syntheticBake(Compression::Block16);
  const fs::path file = dir_ / "scene.gltf";
  writeBytes(file, std::vector<uint8_t>(200, 'x'));
  expectCorrupt(file, b, "not a bounce bake file");
  expectCorrupt(dir_, b, "a directory");
}

TEST_F(BakeFileTest, FailedWritesLeaveNothingBehind) {
  const Bake b = syntheticBake(Compression::Block16);
  // No such folder: the temporary cannot be created.
  const fs::path nowhere = dir_ / "no-such-folder" / "x.bounce-bake";
  try {
    writeBakeFile(nowhere, b);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(nowhere.string()), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(nowhere.parent_path()));

  // The rename fails (a folder is in the way): the temporary is removed, the folder untouched.
  const fs::path blocked = dir_ / "blocked.bounce-bake";
  fs::create_directories(blocked / "inside");
  EXPECT_THROW(writeBakeFile(blocked, b), Error);
  EXPECT_FALSE(fs::exists(blocked.string() + ".tmp"));
  EXPECT_TRUE(fs::is_directory(blocked / "inside"));

  // The disk fills up mid-write (the temporary is a link to /dev/full): an existing good
  // file stays as it was, and no temporary is left.
  if (!fs::exists("/dev/full")) GTEST_SKIP() << "no /dev/full to simulate a full disk";
  const fs::path file = dir_ / "full.bounce-bake";
  const Bake small = syntheticBake(Compression::Block16, 20);
  writeBakeFile(file, small);
  fs::create_symlink("/dev/full", file.string() + ".tmp");
  try {
    writeBakeFile(file, b);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find(file.string() + ": cannot write"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(fs::symlink_status(file.string() + ".tmp")));
  const BakeFileResult r = readBakeFile(file, small.sceneHash, small.params);
  ASSERT_EQ(r.state, BakeFileState::Ok) << r.message;
  EXPECT_EQ(r.bake->patches.size(), 20u);
}

TEST_F(BakeFileTest, RefusesToWriteAnInconsistentBake) {
  const fs::path file = dir_ / "refused.bounce-bake";
  Bake b = syntheticBake(Compression::Block16);
  b.patches.vertexWeights[5].patch[2] = uint32_t(b.patches.size());
  EXPECT_THROW(writeBakeFile(file, b), Error);
  b = syntheticBake(Compression::Block16);
  b.matrix.blockData.pop_back();
  EXPECT_THROW(writeBakeFile(file, b), Error);
  b = syntheticBake(Compression::None);
  b.dense.channel[1][3] = NAN;
  EXPECT_THROW(writeBakeFile(file, b), Error);
  b = syntheticBake(Compression::Block8);
  b.matrix = syntheticBake(Compression::Block16).matrix;  // 16x16 blocks in a block8 bake
  EXPECT_THROW(writeBakeFile(file, b), Error);
  EXPECT_FALSE(fs::exists(file));
  EXPECT_FALSE(fs::exists(file.string() + ".tmp"));
}

TEST(BakeChecksum, EverySingleBitAndLengthCounts) {
  std::vector<uint8_t> data(203);
  for (size_t i = 0; i < data.size(); ++i) data[i] = uint8_t(i * 37 + 11);
  const uint64_t base = bakeChecksum(data.data(), data.size());
  std::vector<uint64_t> seen{base};
  for (size_t i = 0; i < data.size(); ++i)
    for (int bit = 0; bit < 8; ++bit) {
      data[i] ^= uint8_t(1 << bit);
      seen.push_back(bakeChecksum(data.data(), data.size()));
      data[i] ^= uint8_t(1 << bit);
    }
  // Zero runs of every length differ (the length is part of the sum).
  const std::vector<uint8_t> zeros(100, 0);
  for (size_t n = 0; n <= zeros.size(); ++n) seen.push_back(bakeChecksum(zeros.data(), n));
  std::sort(seen.begin(), seen.end());
  EXPECT_EQ(std::adjacent_find(seen.begin(), seen.end()), seen.end());
  EXPECT_EQ(bakeChecksum(data.data(), data.size()), base);
}

TEST(BakeChecksum, FastEnoughForLargeMatrices) {
  std::vector<uint8_t> data(size_t(64) << 20, 0x5a);
  const auto start = std::chrono::steady_clock::now();
  const uint64_t sum = bakeChecksum(data.data(), data.size());
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("checksum of 64 MiB: %.1f ms (%.1f GB/s)\n", seconds * 1e3, data.size() / seconds * 1e-9);
  EXPECT_NE(sum, 0u);
  EXPECT_LT(seconds, 0.5);  // a 200 MB bake file: well under a second
}

}  // namespace
}  // namespace bounce::bake
