// DDS interoperability with an outside implementation: our typed endpoints (Fast DDS 2.9, types
// from fastddsgen, meshsense-topic-probe) against Eclipse Cyclone DDS 0.10 (types from Cyclone's
// own idlc, meshsense-cyclone-peer), every one of the 13 topic types in both directions, per-node
// topics in their partitions, over UDP on loopback only (both sides' configurations; the suite runs
// in a network namespace that has only loopback). docs/topics.md, "Joining from another DDS
// implementation".

#include <unistd.h>

#include <gtest/gtest.h>

#include "tests/integration/topic_names.h"
#include "tests/support/process.h"

namespace meshsense::testing {
namespace {

std::string Bin(const std::string& name) { return BinDir() + "/" + name; }

std::vector<std::string> Cyclone(const std::string& mode, const std::string& suffix,
                                 double timeout_s, std::vector<std::string> extra = {},
                                 const std::string& peer = "meshsense-cyclone-peer") {
  std::vector<std::string> argv = {Bin(peer), mode, "--config", MESHSENSE_CYCLONE_CONFIG};
  argv.insert(argv.end(), {"--suffix", suffix, "--timeout", std::to_string(timeout_s)});
  argv.insert(argv.end(), extra.begin(), extra.end());
  return argv;
}

std::vector<std::string> Probe(const std::string& mode, const std::string& suffix,
                               double timeout_s) {
  return {Bin("meshsense-topic-probe"), mode, "--suffix", suffix, "--timeout",
          std::to_string(timeout_s)};
}

std::string Suffix(const char* tag) { return "_cy" + std::to_string(getpid()) + "_" + tag; }

void ExpectEveryTypeIntact(const std::string& out) {
  for (const char* t : kTopicTypes)
    EXPECT_NE(out.find(std::string(t) + " intact"), std::string::npos) << t << "\n" << out;
}

// Every topic our side writes (per-node ones in partition "n0") is read by Cyclone with every
// field equal; Cyclone's readers in the default partition get none of the per-node samples.
TEST(CycloneInterop, CycloneReadsEveryTopicWeWrite) {
  const std::string suffix = Suffix("rx");
  Process reader(Cyclone("--read", suffix, 40));
  Process writer(Probe("--publish", suffix, 45));
  auto rc = reader.Wait(60);
  ASSERT_TRUE(rc.has_value()) << "the Cyclone reader did not finish";
  EXPECT_EQ(*rc, 0) << reader.Stdout() << reader.Stderr();
  const std::string out = reader.Stdout();
  ExpectEveryTypeIntact(out);
  EXPECT_NE(out.find("default partition: 0 samples"), std::string::npos) << out;
}

// Every topic Cyclone writes (per-node ones in partition "n2", as aircraft 2 would) is read by our
// endpoints with every field equal (the generated operator==).
TEST(CycloneInterop, WeReadEveryTopicCycloneWrites) {
  const std::string suffix = Suffix("tx");
  Process reader(Probe("--receive", suffix, 40));
  Process writer(Cyclone("--write", suffix, 45, {"--node", "2"}));
  auto rc = reader.Wait(60);
  ASSERT_TRUE(rc.has_value()) << "our reader did not finish";
  EXPECT_EQ(*rc, 0) << reader.Stdout() << reader.Stderr() << writer.Stdout();
  ExpectEveryTypeIntact(reader.Stdout());
}

// Runs a Cyclone writer against our reader and expects the match refused over DATA_REPRESENTATION
// for every type, so that nothing is delivered at all, let alone misread. Our reader's window
// (10 s) outlives the writer's decision.
void ExpectRefusedOverDataRepresentation(const std::string& suffix,
                                         std::vector<std::string> writer_args,
                                         const std::string& peer) {
  Process reader(Probe("--receive", suffix, 10));
  writer_args.insert(writer_args.end(), {"--node", "2", "--until-decided"});
  Process writer(Cyclone("--write", suffix, 30, writer_args, peer));
  auto wrc = writer.Wait(40);
  ASSERT_TRUE(wrc.has_value()) << "the Cyclone writer did not finish";
  const std::string wout = writer.Stdout();
  EXPECT_EQ(*wrc, 0) << wout << writer.Stderr();
  EXPECT_EQ(wout.find(" matched"), std::string::npos) << wout;
  for (const char* t : kTopicTypes)
    EXPECT_NE(wout.find(std::string(t) + " incompatible qos data_representation"),
              std::string::npos)
        << t << "\n"
        << wout;
  auto rrc = reader.Wait(30);
  ASSERT_TRUE(rrc.has_value()) << "our reader did not finish";
  EXPECT_EQ(*rrc, 1) << "nothing may arrive";
  const std::string rout = reader.Stdout();
  EXPECT_EQ(rout.find("field changed"), std::string::npos) << rout;
  for (const char* t : kTopicTypes)
    EXPECT_NE(rout.find(std::string(t) + " never arrived"), std::string::npos) << t << "\n" << rout;
}

// A Cyclone writer of our @final types set to XCDR2 (fastddsgen 2.3 / Fast CDR 1.0 read XCDR1
// only): measured, refused at matching.
TEST(CycloneInterop, Xcdr2WriterIsRefusedAtMatching) {
  ExpectRefusedOverDataRepresentation(Suffix("x2"), {"--xcdr2"}, "meshsense-cyclone-peer");
}

// The same IDL with @appendable structs (a newer generator's default for unannotated structs):
// Cyclone's writers pick XCDR2 by themselves and are refused the same way. Why idl/ says @final.
TEST(CycloneInterop, AppendableTypesPickXcdr2AndAreRefused) {
  ExpectRefusedOverDataRepresentation(Suffix("ap"), {}, "meshsense-cyclone-peer-appendable");
}

}  // namespace
}  // namespace meshsense::testing
