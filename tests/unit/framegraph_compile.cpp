// Frame graph compile phases without a GPU: validation, culling, order, lifetimes, usage
// flags, aliasing, history and the Graphviz dump. Plans are compared as plain data.
#include <gtest/gtest.h>

#include "framegraph/graph.h"

namespace fg = bounce::fg;
using fg::Access;
using Names = std::vector<std::string>;

namespace {

const fg::BufferDesc kBuffer{4096};
const fg::ImageDesc kImage{VK_FORMAT_R16G16B16A16_SFLOAT, {64, 32}};

// A pass that writes a fresh transient buffer and returns it.
fg::BufferHandle produce(fg::Graph& g, const std::string& name, const fg::BufferDesc& d = kBuffer) {
  fg::BufferHandle out;
  g.addPass(
      name, [&](fg::PassBuilder& b) { out = b.write(b.create(name + ".out", d), Access::StorageWriteCompute); },
      [](fg::PassContext&) {});
  return out;
}

// A pass that reads `in` and writes a fresh transient.
fg::BufferHandle transform(fg::Graph& g, const std::string& name, fg::BufferHandle in) {
  fg::BufferHandle out;
  g.addPass(
      name,
      [&](fg::PassBuilder& b) {
        b.read(in, Access::StorageReadCompute);
        out = b.write(b.create(name + ".out", kBuffer), Access::StorageWriteCompute);
      },
      [](fg::PassContext&) {});
  return out;
}

// A pass that reads `in` and writes the imported buffer `sink` (a side effect).
fg::BufferHandle consume(fg::Graph& g, const std::string& name, fg::BufferHandle in,
                         fg::BufferHandle sink) {
  fg::BufferHandle out;
  g.addPass(
      name,
      [&](fg::PassBuilder& b) {
        b.read(in, Access::StorageReadCompute);
        out = b.write(sink, Access::StorageWriteCompute);
      },
      [](fg::PassContext&) {});
  return out;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const fg::GraphError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

// ---- Validation ----

TEST(FramegraphValidate, StaleWriteNamesPassAndResource) {
  fg::Graph g;
  fg::BufferHandle v0 = g.importBuffer("counts", VK_NULL_HANDLE, kBuffer);
  g.addPass("first", [&](fg::PassBuilder& b) { b.write(v0, Access::StorageWriteCompute); },
            [](fg::PassContext&) {});
  std::string msg = errorOf([&] {
    g.addPass("second", [&](fg::PassBuilder& b) { b.write(v0, Access::StorageWriteCompute); },
              [](fg::PassContext&) {});
  });
  EXPECT_NE(msg.find("stale"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'second'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'counts'"), std::string::npos) << msg;
}

TEST(FramegraphValidate, ReadOfUnwrittenTransient) {
  fg::Graph g;
  std::string msg = errorOf([&] {
    g.addPass(
        "reader",
        [&](fg::PassBuilder& b) { b.read(b.create("scratch", kBuffer), Access::StorageReadCompute); },
        [](fg::PassContext&) {});
  });
  EXPECT_NE(msg.find("no pass wrote"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'reader'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'scratch'"), std::string::npos) << msg;
}

TEST(FramegraphValidate, ReadOfImportIsAllowed) {
  fg::Graph g;
  fg::BufferHandle in = g.importBuffer("input", VK_NULL_HANDLE, kBuffer);
  EXPECT_NO_THROW(transform(g, "t", in));
}

TEST(FramegraphValidate, HandleFromAnotherGraph) {
  fg::Graph a, b;
  fg::BufferHandle foreign = produce(a, "p");
  std::string msg = errorOf([&] { transform(b, "user", foreign); });
  EXPECT_NE(msg.find("'user'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not from this graph"), std::string::npos) << msg;
  std::string empty = errorOf([&] { transform(b, "user2", fg::BufferHandle{}); });
  EXPECT_NE(empty.find("'user2'"), std::string::npos) << empty;
}

TEST(FramegraphValidate, AccessMustFitResourceAndDirection) {
  fg::Graph g;
  fg::BufferHandle buf = produce(g, "p");
  std::string wrongKind = errorOf([&] {
    g.addPass("sampler", [&](fg::PassBuilder& b) { b.read(buf, Access::SampledFragment); },
              [](fg::PassContext&) {});
  });
  EXPECT_NE(wrongKind.find("'sampler'"), std::string::npos) << wrongKind;
  EXPECT_NE(wrongKind.find("'p.out'"), std::string::npos) << wrongKind;
  std::string wrongDirection = errorOf([&] {
    g.addPass("w", [&](fg::PassBuilder& b) { b.write(buf, Access::StorageReadCompute); },
              [](fg::PassContext&) {});
  });
  EXPECT_NE(wrongDirection.find("'w'"), std::string::npos) << wrongDirection;
  std::string twice = errorOf([&] {
    g.addPass("twice",
              [&](fg::PassBuilder& b) {
                b.read(buf, Access::StorageReadCompute);
                b.write(buf, Access::StorageWriteCompute);
              },
              [](fg::PassContext&) {});
  });
  EXPECT_NE(twice.find("twice"), std::string::npos) << twice;
}

TEST(FramegraphValidate, CycleThroughOlderVersionsNamesPassesAndResources) {
  // B reads Y0 and writes X1; C reads X0 and writes Y1: B must precede C (C overwrites
  // what B reads) and C must precede B. Both write imports, so both survive.
  fg::Graph g;
  fg::BufferHandle x0 = g.importBuffer("X", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle y0 = g.importBuffer("Y", VK_NULL_HANDLE, kBuffer);
  g.addPass("B",
            [&](fg::PassBuilder& b) {
              b.read(y0, Access::StorageReadCompute);
              b.write(x0, Access::StorageWriteCompute);
            },
            [](fg::PassContext&) {});
  g.addPass("C",
            [&](fg::PassBuilder& b) {
              b.read(x0, Access::StorageReadCompute);
              b.write(y0, Access::StorageWriteCompute);
            },
            [](fg::PassContext&) {});
  std::string msg = errorOf([&] { g.compile(); });
  EXPECT_NE(msg.find("cycle"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'B'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'C'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'X'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'Y'"), std::string::npos) << msg;
}

// ---- Culling ----

TEST(FramegraphCull, PassWithoutConsumerIsAbsent) {
  fg::Graph g;
  fg::BufferHandle sink = g.importBuffer("sink", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle a = produce(g, "a");
  produce(g, "unused");
  consume(g, "c", a, sink);
  fg::CompiledGraph plan = g.compile();
  EXPECT_EQ(plan.passNames(), (Names{"a", "c"}));
  EXPECT_EQ(plan.culled, (std::vector<bool>{false, true, false}));
  EXPECT_EQ(plan.resources[plan.findResource("unused.out")].physical, fg::kNone);
}

TEST(FramegraphCull, ChainIsCulledTransitively) {
  fg::Graph g;
  fg::BufferHandle a = produce(g, "a");
  fg::BufferHandle b = transform(g, "b", a);
  transform(g, "c", b);
  fg::CompiledGraph plan = g.compile();
  EXPECT_TRUE(plan.passes.empty());
  EXPECT_EQ(plan.culled, (std::vector<bool>{true, true, true}));
  EXPECT_TRUE(plan.physicals.empty()) << "a culled pass's transients are never created";
}

TEST(FramegraphCull, SideEffectPassIsKept) {
  fg::Graph g;
  fg::BufferHandle a = produce(g, "a");
  g.addPass("debug",
            [&](fg::PassBuilder& b) {
              b.read(a, Access::StorageReadCompute);
              b.sideEffect();
            },
            [](fg::PassContext&) {});
  produce(g, "dropped");
  EXPECT_EQ(g.compile().passNames(), (Names{"a", "debug"}));
}

TEST(FramegraphCull, OverwritingWriteDoesNotKeepEarlierWriter) {
  // "clear" writes v1, nobody reads it; "fill" overwrites (TransferDst keeps no contents).
  // "blend" writes with ColorAttachment, which keeps contents, so it needs "base".
  fg::Graph g;
  fg::BufferHandle out = g.importBuffer("out", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle t;
  g.addPass("clear", [&](fg::PassBuilder& b) { t = b.write(b.create("t", kBuffer), Access::TransferDst); },
            [](fg::PassContext&) {});
  g.addPass("fill", [&](fg::PassBuilder& b) { t = b.write(t, Access::TransferDst); },
            [](fg::PassContext&) {});
  consume(g, "use", t, out);
  fg::ImageHandle img = g.importImage("target", VK_NULL_HANDLE, VK_NULL_HANDLE, kImage);
  fg::ImageHandle base;
  g.addPass("base", [&](fg::PassBuilder& b) { base = b.write(b.create("base", kImage), Access::ColorAttachment); },
            [](fg::PassContext&) {});
  g.addPass("blend", [&](fg::PassBuilder& b) { base = b.write(base, Access::ColorAttachment); },
            [](fg::PassContext&) {});
  g.addPass("copy",
            [&](fg::PassBuilder& b) {
              b.read(base, Access::TransferSrc);
              b.write(img, Access::TransferDst);
            },
            [](fg::PassContext&) {});
  EXPECT_EQ(g.compile().passNames(), (Names{"fill", "use", "base", "blend", "copy"}));
}

// ---- Order ----

TEST(FramegraphOrder, IndependentPassesKeepDeclarationOrder) {
  fg::Graph g;
  fg::BufferHandle s1 = g.importBuffer("s1", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle s2 = g.importBuffer("s2", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle a = produce(g, "a");
  fg::BufferHandle b = produce(g, "b");
  consume(g, "useB", b, s1);
  consume(g, "useA", a, s2);
  EXPECT_EQ(g.compile().passNames(), (Names{"a", "b", "useB", "useA"}));
}

TEST(FramegraphOrder, ReaderOfOlderVersionRunsBeforeLaterWriter) {
  // "late" is declared after "overwrite" but reads version 1, which "overwrite" replaces:
  // the write-after-read edge moves "late" before "overwrite".
  fg::Graph g;
  fg::BufferHandle s = g.importBuffer("s", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle out = g.importBuffer("out", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle v1;
  g.addPass("init", [&](fg::PassBuilder& b) { v1 = b.write(s, Access::StorageWriteCompute); },
            [](fg::PassContext&) {});
  g.addPass("overwrite", [&](fg::PassBuilder& b) { b.write(v1, Access::StorageReadWriteCompute); },
            [](fg::PassContext&) {});
  consume(g, "late", v1, out);
  fg::CompiledGraph plan = g.compile();
  EXPECT_EQ(plan.passNames(), (Names{"init", "late", "overwrite"}));
}

// ---- Lifetimes, usage, aliasing ----

TEST(FramegraphLifetimes, FirstAndLastUseInExecutionOrder) {
  fg::Graph g;
  fg::BufferHandle sink = g.importBuffer("sink", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle a = produce(g, "a");         // 0
  fg::BufferHandle b = transform(g, "b", a);    // 1
  fg::BufferHandle c = transform(g, "c", b);    // 2
  consume(g, "d", c, sink);                     // 3
  fg::CompiledGraph plan = g.compile();
  const fg::CompiledResource& ra = plan.resources[plan.findResource("a.out")];
  const fg::CompiledResource& rc = plan.resources[plan.findResource("c.out")];
  EXPECT_EQ(ra.firstUse, 0u);
  EXPECT_EQ(ra.lastUse, 1u);
  EXPECT_EQ(rc.firstUse, 2u);
  EXPECT_EQ(rc.lastUse, 3u);
  const fg::CompiledResource& rs = plan.resources[plan.findResource("sink")];
  EXPECT_EQ(rs.firstUse, 3u);
  EXPECT_EQ(rs.lastUse, 3u);
}

TEST(FramegraphUsage, ImageUsageIsTheUnionOfItsAccesses) {
  fg::Graph g;
  fg::ImageHandle out = g.importImage("out", VK_NULL_HANDLE, VK_NULL_HANDLE, kImage);
  fg::ImageHandle img;
  g.addPass("draw", [&](fg::PassBuilder& b) { img = b.write(b.create("img", kImage), Access::ColorAttachment); },
            [](fg::PassContext&) {});
  g.addPass("filter",
            [&](fg::PassBuilder& b) {
              b.read(img, Access::SampledCompute);
              b.write(out, Access::StorageWriteCompute);
            },
            [](fg::PassContext&) {});
  g.addPass("copy",
            [&](fg::PassBuilder& b) {
              b.read(img, Access::TransferSrc);
              b.sideEffect();
            },
            [](fg::PassContext&) {});
  fg::CompiledGraph plan = g.compile();
  uint32_t r = plan.findResource("img");
  EXPECT_EQ(plan.resources[r].usage, uint32_t(VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT |
                                              VK_IMAGE_USAGE_SAMPLED_BIT |
                                              VK_IMAGE_USAGE_TRANSFER_SRC_BIT));
  EXPECT_EQ(plan.physicals[plan.resources[r].physical].usage, plan.resources[r].usage);
}

TEST(FramegraphUsage, BufferUsage) {
  fg::Graph g;
  fg::BufferHandle args;
  g.addPass("build", [&](fg::PassBuilder& b) { args = b.write(b.create("args", kBuffer), Access::StorageWriteCompute); },
            [](fg::PassContext&) {});
  g.addPass("draw",
            [&](fg::PassBuilder& b) {
              b.read(args, Access::IndirectArgs);
              b.sideEffect();
            },
            [](fg::PassContext&) {});
  fg::CompiledGraph plan = g.compile();
  EXPECT_EQ(plan.resources[plan.findResource("args")].usage,
            uint32_t(VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT));
}

TEST(FramegraphAlias, EqualDisjointTransientsShareOnePhysical) {
  fg::Graph g;
  fg::BufferHandle sink = g.importBuffer("sink", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle a = produce(g, "a");       // a.out lives 0..1
  fg::BufferHandle b = transform(g, "b", a);  // b.out lives 1..2
  fg::BufferHandle c = transform(g, "c", b);  // c.out lives 2..3: disjoint from a.out
  consume(g, "d", c, sink);
  fg::CompiledGraph plan = g.compile();
  auto phys = [&](const char* n) { return plan.resources[plan.findResource(n)].physical; };
  EXPECT_EQ(phys("a.out"), phys("c.out"));
  EXPECT_NE(phys("a.out"), phys("b.out")) << "overlapping lifetimes must not share";
  EXPECT_NE(phys("sink"), phys("a.out")) << "imports are never aliased";
  EXPECT_EQ(plan.physicals.size(), 3u);  // a/c, b, sink
  EXPECT_EQ(plan.physicals[phys("a.out")].resources,
            (std::vector<uint32_t>{plan.findResource("a.out"), plan.findResource("c.out")}));
}

TEST(FramegraphAlias, DifferentDescriptionsDoNotShare) {
  fg::Graph g;
  fg::BufferHandle sink = g.importBuffer("sink", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle a = produce(g, "a", fg::BufferDesc{100});
  fg::BufferHandle b = transform(g, "b", a);
  fg::BufferHandle c;
  g.addPass("c",
            [&](fg::PassBuilder& pb) {
              pb.read(b, Access::StorageReadCompute);
              c = pb.write(pb.create("c.out", fg::BufferDesc{200}), Access::StorageWriteCompute);
            },
            [](fg::PassContext&) {});
  consume(g, "d", c, sink);
  fg::CompiledGraph plan = g.compile();
  EXPECT_NE(plan.resources[plan.findResource("a.out")].physical,
            plan.resources[plan.findResource("c.out")].physical);
}

// ---- History ----

TEST(FramegraphHistory, PreviousAndCurrentSwapAfterAFrame) {
  fg::HistoryStore store;
  uint32_t slots[3][2];
  for (int frame = 0; frame < 3; ++frame) {
    fg::Graph g;
    fg::HistoryBuffer h = g.useHistory(store, "accum", kBuffer);
    EXPECT_EQ(h.valid, frame > 0);
    g.addPass("accumulate",
              [&](fg::PassBuilder& b) {
                b.read(h.previous, Access::StorageReadCompute);
                b.write(h.current, Access::StorageWriteCompute);
              },
              [](fg::PassContext&) {});
    fg::CompiledGraph plan = g.compile();
    ASSERT_EQ(plan.passNames(), (Names{"accumulate"})) << "writing history is a side effect";
    const fg::Physical& prev = plan.physicals[plan.resources[plan.findResource("accum.previous")].physical];
    const fg::Physical& cur = plan.physicals[plan.resources[plan.findResource("accum.current")].physical];
    slots[frame][0] = prev.historySlot;
    slots[frame][1] = cur.historySlot;
    EXPECT_NE(prev.historySlot, cur.historySlot);
    EXPECT_EQ(prev.origin, fg::Origin::History);
    EXPECT_EQ(prev.resources.size(), 1u) << "history is never aliased";
    store.endFrame(plan);
    EXPECT_EQ(store.framesWritten("accum"), uint64_t(frame + 1));
  }
  EXPECT_EQ(slots[1][0], slots[0][1]) << "last frame's current is this frame's previous";
  EXPECT_EQ(slots[2][0], slots[1][1]);
  EXPECT_EQ(slots[2][1], slots[0][1]);
}

TEST(FramegraphHistory, PreviousIsReadOnlyAndUnwrittenHistoryDoesNotSwap) {
  fg::HistoryStore store;
  fg::Graph g;
  fg::HistoryImage h = g.useHistory(store, "taa", kImage);
  std::string msg = errorOf([&] {
    g.addPass("bad", [&](fg::PassBuilder& b) { b.write(h.previous, Access::StorageWriteCompute); },
              [](fg::PassContext&) {});
  });
  EXPECT_NE(msg.find("'taa.previous'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'bad'"), std::string::npos) << msg;
  uint32_t before = store.currentSlot("taa");
  store.endFrame(g.compile());
  EXPECT_EQ(store.currentSlot("taa"), before);
  EXPECT_EQ(store.framesWritten("taa"), 0u);
}

TEST(FramegraphHistory, NeverAliasedWithTransients) {
  fg::HistoryStore store;
  fg::Graph g;
  fg::HistoryBuffer h = g.useHistory(store, "hist", kBuffer);
  fg::BufferHandle a = produce(g, "a");
  g.addPass("blend",
            [&](fg::PassBuilder& b) {
              b.read(a, Access::StorageReadCompute);
              b.write(h.current, Access::StorageWriteCompute);
            },
            [](fg::PassContext&) {});
  fg::BufferHandle later = produce(g, "later");
  g.addPass("use", [&](fg::PassBuilder& b) { b.read(later, Access::StorageReadCompute); b.sideEffect(); },
            [](fg::PassContext&) {});
  fg::CompiledGraph plan = g.compile();
  uint32_t hp = plan.resources[plan.findResource("hist.current")].physical;
  EXPECT_EQ(plan.physicals[hp].resources.size(), 1u);
  EXPECT_EQ(plan.resources[plan.findResource("a.out")].physical,
            plan.resources[plan.findResource("later.out")].physical)
      << "the transients alone do share";
}

// ---- Graphviz ----

TEST(FramegraphGraphviz, ContainsEveryPassAndMarksCulledOnes) {
  fg::Graph g;
  fg::BufferHandle sink = g.importBuffer("sink", VK_NULL_HANDLE, kBuffer);
  fg::BufferHandle a = produce(g, "producer");
  produce(g, "orphan");
  consume(g, "consumer", a, sink);
  fg::CompiledGraph plan = g.compile();
  std::string dot = g.graphviz(plan);
  EXPECT_EQ(dot.rfind("digraph", 0), 0u);
  for (const char* name : {"producer", "orphan", "consumer", "sink v1", "producer.out v1"})
    EXPECT_NE(dot.find(name), std::string::npos) << name;
  size_t orphanLine = dot.find("\"orphan\"");
  ASSERT_NE(orphanLine, std::string::npos);
  std::string line = dot.substr(orphanLine, dot.find('\n', orphanLine) - orphanLine);
  EXPECT_NE(line.find("dashed"), std::string::npos) << line;
  size_t producerLine = dot.find("producer\"");
  std::string pline = dot.substr(producerLine, dot.find('\n', producerLine) - producerLine);
  EXPECT_EQ(pline.find("dashed"), std::string::npos) << pline;
}

TEST(FramegraphValidate, ImportFinalAccessNoneIsRejected) {
  fg::Graph g;
  std::string msg = errorOf([&] { g.importBuffer("out", VK_NULL_HANDLE, kBuffer, Access::None, Access::None); });
  EXPECT_NE(msg.find("'out'"), std::string::npos) << msg;
}
