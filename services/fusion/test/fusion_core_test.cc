#include "services/fusion/fusion_core.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <random>

#include <gtest/gtest.h>

#include "common/models/rssi.h"
#include "tests/support/temp_dir.h"

namespace meshsense::fusion {
namespace {

constexpr int64_t kS = 1'000'000'000;
constexpr int64_t kT0 = 1'700'000'000 * kS;
const estimation::Vec4 kEmitter(120.0, -80.0, models::kKappaTruth, models::kAlphaTruth);

std::string TempJournal() { return testing::MakeTempDir("fc") + "/fusion.journal"; }

FusionOptions Options(const std::string& journal) {
  FusionOptions o;
  o.journal.path = journal;
  o.journal.sync_interval_s = 0.05;
  return o;
}

// A 5 Hz beacon seen by an aircraft circling (0, 0) at 300 m radius, 100 m up, 60 s per orbit.
msg::RssiSample Sample(uint64_t seq, std::mt19937& rng, uint32_t emitter = 5) {
  const double t = static_cast<double>(seq) * 0.2;
  const double a = 2 * M_PI * t / 60.0;
  const estimation::Vec3 s(300 * std::cos(a), 300 * std::sin(a), 100);
  std::normal_distribution<double> noise(0.0, models::kSigmaDb);
  msg::RssiSample m;
  m.seq(seq);
  m.stamp_ns(kT0 + static_cast<int64_t>(t * 1e9));
  m.emitter_id(emitter);
  m.rssi_dbm(static_cast<float>(models::RssiPredict(kEmitter, s) + noise(rng)));
  m.pose().x_m(s.x());
  m.pose().y_m(s.y());
  m.pose().z_m(s.z());
  m.pose().psi_rad(static_cast<float>(a + M_PI / 2));
  m.flags(0x03);
  return m;
}

double PositionError(const estimation::Vec4& m) {
  return std::hypot(m[0] - kEmitter[0], m[1] - kEmitter[1]);
}

TEST(FusionCore, LiveStreamConvergesAndEstimatesAreRateLimited) {
  Health h;
  FusionCore c(Options(TempJournal()), h);
  std::mt19937 rng(7);
  std::vector<msg::TargetEstimate> est;
  int64_t steady = kS;
  double first_error = -1;
  for (uint64_t seq = 1; seq <= 1500; ++seq) {
    c.Add(1, Sample(seq, rng), Source::kLive, kT0 + 400 * kS, steady);
    if (seq == 1) first_error = PositionError(c.filter(5)->mean());
    steady += kS / 1000;  // a burst: 1 ms apart
    c.DueEstimates(steady, /*min_interval_ns=*/kS / 10, &est);
  }
  c.Flush();
  // 1.5 s of steady time at one per 100 ms.
  EXPECT_GE(est.size(), 14u);
  EXPECT_LE(est.size(), 16u);
  EXPECT_EQ(est.back().estimator(), msg::ESTIMATOR_UKF);
  EXPECT_EQ(est.back().emitter_id(), 5u);
  const double err = PositionError(c.filter(5)->mean());
  EXPECT_LT(err, 40.0) << "first " << first_error;
  EXPECT_LT(err, first_error / 3);
  EXPECT_EQ(h.Value("fused_live"), 1500u);
  EXPECT_EQ(c.held(), 1500u);
  EXPECT_EQ(c.missing(), 0u);
  // Duplicates are dropped.
  std::mt19937 rng2(7);
  c.Add(1, Sample(10, rng2), Source::kBackfill, kT0 + 400 * kS, steady);
  EXPECT_EQ(h.Value("duplicates"), 1u);
  EXPECT_EQ(c.held(), 1500u);
}

TEST(FusionCore, AQuietVehicleThatIsHeardIsAskedForEverythingAfterItsHighest) {
  Health h;
  FusionCore c(Options(TempJournal()), h);
  std::mt19937 rng(3);
  const int64_t now = kT0 + 100 * kS;
  for (uint64_t seq = 1; seq <= 10; ++seq) c.Add(3, Sample(seq, rng), Source::kLive, now, kS);
  std::vector<msg::BackfillRequest> req;
  // Live samples still arriving: nothing is asked for.
  c.OnVehicleHeard(3, kS);
  c.DueRequests(now, kS + kS / 2, &req);
  EXPECT_TRUE(req.empty());
  // Quiet for longer than link_alive_s and not heard either: the link may be down, no request.
  c.DueRequests(now, 10 * kS, &req);
  EXPECT_TRUE(req.empty());
  // Heard (its heartbeat) but quiet: ask for everything after seq 10, once per retry period.
  c.OnVehicleHeard(3, 20 * kS);
  c.DueRequests(now, 20 * kS, &req);
  ASSERT_EQ(req.size(), 1u);
  EXPECT_EQ(req[0].vehicle_id(), 3u);
  EXPECT_TRUE(req[0].include_newer());
  EXPECT_EQ(req[0].highest_seen(), 10u);
  EXPECT_TRUE(req[0].missing().empty());
  req.clear();
  c.OnVehicleHeard(3, 21 * kS);
  c.DueRequests(now, 21 * kS, &req);
  EXPECT_TRUE(req.empty()) << "within the retry period";
  c.OnVehicleHeard(3, 20 * kS + static_cast<int64_t>(Options("").backfill_retry_s * 1e9));
  c.DueRequests(now, 20 * kS + static_cast<int64_t>(Options("").backfill_retry_s * 1e9), &req);
  EXPECT_EQ(req.size(), 1u);
  // A vehicle never heard of before (every live sample lost) that is heard: asked from seq 1.
  req.clear();
  c.OnVehicleHeard(4, 30 * kS);
  c.DueRequests(now, 30 * kS, &req);
  ASSERT_EQ(req.size(), 1u);
  EXPECT_EQ(req[0].vehicle_id(), 4u);
  EXPECT_EQ(req[0].highest_seen(), 0u);
  EXPECT_TRUE(req[0].include_newer());
}

TEST(FusionCore, GapsAreAskedForOnceTheLinkIsBackAndBackfillFillsThem) {
  Health h;
  FusionCore c(Options(TempJournal()), h);
  std::mt19937 rng(1);
  std::vector<msg::RssiSample> all;
  for (uint64_t seq = 1; seq <= 60; ++seq) all.push_back(Sample(seq, rng));
  const int64_t now = kT0 + 100 * kS;
  for (uint64_t seq = 1; seq <= 10; ++seq) c.Add(2, all[seq - 1], Source::kLive, now, kS);
  std::vector<msg::BackfillRequest> req;
  c.DueRequests(now, 100 * kS, &req);
  EXPECT_TRUE(req.empty()) << "nothing missing";
  // Link down for a while (nothing), then back: 31..40 arrive live.
  for (uint64_t seq = 31; seq <= 40; ++seq) c.Add(2, all[seq - 1], Source::kLive, now, 200 * kS);
  EXPECT_EQ(c.missing(), 20u);
  c.DueRequests(now, 200 * kS, &req);
  EXPECT_TRUE(req.empty()) << "within the grace period";
  c.DueRequests(now, 200 * kS + kS / 2, &req);
  ASSERT_EQ(req.size(), 1u);
  EXPECT_EQ(req[0].vehicle_id(), 2u);
  EXPECT_EQ(req[0].highest_seen(), 40u);
  ASSERT_EQ(req[0].missing().size(), 1u);
  EXPECT_EQ(req[0].missing()[0].first(), 11u);
  EXPECT_EQ(req[0].missing()[0].last(), 30u);
  // While the answer makes progress, no new request.
  req.clear();
  for (uint64_t seq = 11; seq <= 20; ++seq)
    c.Add(2, all[seq - 1], Source::kBackfill, now, 200 * kS + kS);
  c.OnBatchChunk(2, req.empty() ? 1 : 0, false, 200 * kS + kS);
  c.DueRequests(now, 200 * kS + 2 * kS, &req);
  EXPECT_TRUE(req.empty());
  for (uint64_t seq = 21; seq <= 30; ++seq)
    c.Add(2, all[seq - 1], Source::kBackfill, now, 200 * kS + 2 * kS);
  c.OnBatchChunk(2, 1, true, 200 * kS + 2 * kS);
  EXPECT_EQ(c.missing(), 0u);
  c.DueRequests(now, 200 * kS + 3 * kS, &req);
  EXPECT_TRUE(req.empty());
  EXPECT_EQ(h.Value("fused_late"), 20u);
  EXPECT_EQ(h.Value("fused_live"), 20u);
  // The batch job carries all 40, once the late data has settled.
  std::vector<BatchJob> jobs;
  c.DueBatchJobs(200 * kS + 2 * kS, /*periodic=*/false, kS, &jobs);
  EXPECT_TRUE(jobs.empty()) << "not settled yet";
  c.DueBatchJobs(200 * kS + 4 * kS, /*periodic=*/false, kS, &jobs);
  ASSERT_EQ(jobs.size(), 1u);
  EXPECT_EQ(jobs[0].added.size(), 40u);
  EXPECT_EQ(jobs[0].total, 40u);
  EXPECT_EQ(jobs[0].late, 20u);
  // Prior position: the first measuring aircraft's.
  EXPECT_DOUBLE_EQ(jobs[0].prior_mean[0], all[0].pose().x_m());
  EXPECT_DOUBLE_EQ(jobs[0].prior_mean[2], 11.5);
}

TEST(FusionCore, NoRequestWhileTheLinkIsDown) {
  Health h;
  FusionCore c(Options(TempJournal()), h);
  std::mt19937 rng(1);
  const int64_t now = kT0 + 100 * kS;
  c.Add(1, Sample(1, rng), Source::kLive, now, kS);
  Sample(2, rng);
  c.Add(1, Sample(3, rng), Source::kLive, now, kS);
  std::vector<msg::BackfillRequest> req;
  c.DueRequests(now, kS + kS / 10, &req);  // the gap is new
  EXPECT_TRUE(req.empty());
  c.DueRequests(now, 4 * kS, &req);  // 3 s without live samples: the link is down
  EXPECT_TRUE(req.empty());
  c.Add(1, Sample(4, rng), Source::kLive, now, 4 * kS);  // back
  c.DueRequests(now, 4 * kS + kS / 10, &req);
  ASSERT_EQ(req.size(), 1u);
  EXPECT_EQ(req[0].missing()[0].first(), 2u);
  EXPECT_EQ(req[0].missing()[0].last(), 2u);
}

TEST(FusionCore, RestartReplaysTheJournalExactlyAndDropsWhatItHeld) {
  const std::string path = TempJournal();
  estimation::Vec4 mean_before;
  {
    Health h;
    FusionCore c(Options(path), h);
    std::mt19937 rng(3);
    for (uint64_t seq = 1; seq <= 300; ++seq) {
      if (seq > 100 && seq <= 120) continue;  // a gap
      c.Add(4, Sample(seq, rng), Source::kLive, kT0 + 100 * kS, kS);
    }
    c.Flush();
    mean_before = c.filter(5)->mean();
  }
  Health h;
  FusionCore c(Options(path), h);
  EXPECT_EQ(c.replayed(), 280u);
  EXPECT_EQ(c.held(), 280u);
  EXPECT_EQ(c.missing(), 20u);
  const estimation::Vec4 mean_after = c.filter(5)->mean();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(mean_after[i], mean_before[i]) << "bit for bit";
  std::mt19937 rng(3);
  for (uint64_t seq = 1; seq <= 300; ++seq) {
    const auto s = Sample(seq, rng);
    c.Add(4, s, Source::kBackfill, kT0 + 100 * kS, kS);
  }
  EXPECT_EQ(h.Value("duplicates"), 280u);
  EXPECT_EQ(h.Value("fused_late"), 20u);
  EXPECT_EQ(c.missing(), 0u);
}

TEST(FusionCore, UnflushedRecordsAreNotHeldAfterACrash) {
  const std::string path = TempJournal();
  {
    Health h;
    FusionCore c(Options(path), h);
    std::mt19937 rng(3);
    for (uint64_t seq = 1; seq <= 50; ++seq)
      c.Add(1, Sample(seq, rng), Source::kLive, kT0 + 100 * kS, kS);
    c.Flush();
    for (uint64_t seq = 51; seq <= 60; ++seq)
      c.Add(1, Sample(seq, rng), Source::kLive, kT0 + 100 * kS, kS);
    // Destroying the core flushes, so simulate the crash by cutting the file back.
    c.Flush();
  }
  std::filesystem::resize_file(
      path, std::filesystem::file_size(path) - 10 * io::Journal::RecordBytes(64) - 7);
  Health h;
  FusionCore c(Options(path), h);
  EXPECT_EQ(c.held(), 49u);
  EXPECT_EQ(h.Value("journal_torn_bytes"), io::Journal::RecordBytes(64) - 7);
  std::mt19937 rng(3);
  for (uint64_t seq = 1; seq <= 61; ++seq)
    c.Add(1, Sample(seq, rng), Source::kLive, kT0 + 100 * kS, 2 * kS);
  EXPECT_EQ(c.held(), 61u);
  EXPECT_EQ(h.Value("duplicates"), 49u);
}

TEST(FusionCore, BadSamplesAreCountedAndHeldSoTheyAreNotAskedForAgain) {
  Health h;
  FusionOptions o = Options(TempJournal());
  o.vehicles = {1};
  o.emitters = {5};
  FusionCore c(o, h);
  std::mt19937 rng(9);
  const int64_t now = kT0 + 100 * kS;
  uint64_t seq = 0;
  auto next = [&] { return Sample(++seq, rng); };
  c.Add(1, next(), Source::kLive, now, kS);
  auto s = next();
  s.rssi_dbm(NAN);
  c.Add(1, s, Source::kLive, now, kS);
  s = next();
  s.rssi_dbm(INFINITY);
  c.Add(1, s, Source::kLive, now, kS);
  s = next();
  s.emitter_id(6);
  c.Add(1, s, Source::kLive, now, kS);
  s = next();
  s.stamp_ns(now + 3600 * kS);
  c.Add(1, s, Source::kLive, now, kS);
  s = next();
  s.pose().z_m(-5000);
  c.Add(1, s, Source::kLive, now, kS);
  s = next();
  s.pose().x_m(NAN);
  c.Add(1, s, Source::kLive, now, kS);
  s = next();
  s.flags(0x02);  // no pose
  c.Add(1, s, Source::kLive, now, kS);
  s = next();
  s.flags(0x80);  // tombstone
  c.Add(1, s, Source::kBackfill, now, kS);
  c.Add(3, next(), Source::kLive, now, kS);  // unknown vehicle
  s = next();
  s.seq(1'000'000'000);
  c.Add(1, s, Source::kLive, now, kS);
  EXPECT_EQ(h.Value("bad_rssi"), 2u);
  EXPECT_EQ(h.Value("unknown_emitter"), 1u);
  EXPECT_EQ(h.Value("bad_stamp"), 1u);
  EXPECT_EQ(h.Value("bad_pose"), 2u);
  EXPECT_EQ(h.Value("no_pose"), 1u);
  EXPECT_EQ(h.Value("lost_at_source"), 1u);
  EXPECT_EQ(h.Value("rejected_measurement_vehicle"), 1u);
  EXPECT_EQ(h.Value("bad_seq"), 1u);
  EXPECT_EQ(h.Value("fused_live"), 1u);
  EXPECT_EQ(c.held(), 9u);
  EXPECT_EQ(c.seqs(1)->highest(), 9u);
  EXPECT_EQ(c.missing(), 0u);
}

// A straight pass leaves the range ring's two sides equally likely (the mirror image across the
// track fits every measurement as well): the search area decides the side (docs/estimation.md
// "Search areas"), for the live Gaussian sum and for the batch's prior.
TEST(FusionCore, TheSearchAreaDecidesWhichSideOfTheRangeRing) {
  const estimation::Vec4 emitter(0.0, 500.0, models::kKappaTruth, models::kAlphaTruth);
  const auto pass = [&](std::optional<Eigen::Vector2d> area_at) {
    Health h;
    FusionOptions o = Options(TempJournal());
    if (area_at) o.search[5] = estimation::RssiGaussianSumUkf::Area{*area_at, 300.0};
    FusionCore c(o, h);
    std::mt19937 rng(3);
    std::normal_distribution<double> noise(0.0, models::kSigmaDb);
    for (uint64_t seq = 1; seq <= 200; ++seq) {  // 40 s at 5 Hz along y = 0, 10 m/s
      const double t = static_cast<double>(seq) * 0.2;
      const estimation::Vec3 at(-200.0 + 10.0 * t, 0.0, 100.0);
      msg::RssiSample m;
      m.seq(seq);
      m.stamp_ns(kT0 + static_cast<int64_t>(t * 1e9));
      m.emitter_id(5);
      m.rssi_dbm(static_cast<float>(models::RssiPredict(emitter, at) + noise(rng)));
      m.pose().x_m(at.x());
      m.pose().y_m(at.y());
      m.pose().z_m(at.z());
      m.flags(0x03);
      c.Add(1, m, Source::kLive, kT0 + 60 * kS, kS + static_cast<int64_t>(seq) * kS / 100);
    }
    std::vector<BatchJob> jobs;
    c.DueBatchJobs(10 * kS, /*periodic=*/true, 0, &jobs);
    EXPECT_EQ(jobs.size(), 1u);
    EXPECT_EQ(jobs.empty() ? false : jobs[0].prior_cov.has_value(), area_at.has_value());
    if (area_at && !jobs.empty() && jobs[0].prior_cov) {
      EXPECT_DOUBLE_EQ((*jobs[0].prior_cov)(0, 0), 300.0 * 300.0);
      EXPECT_DOUBLE_EQ(jobs[0].prior_mean[1], area_at->y());
    }
    return c.filter(5)->mean();
  };
  // The true side, and the mirror side: the estimate follows the area, 500 m from the track.
  EXPECT_GT(pass(Eigen::Vector2d(100.0, 400.0))[1], 350.0);
  EXPECT_LT(pass(Eigen::Vector2d(100.0, -400.0))[1], -350.0);
  // Without an area the two sides stay equally weighted: the mixture's mean is near the track.
  EXPECT_LT(std::abs(pass(std::nullopt)[1]), 200.0);
}

}  // namespace
}  // namespace meshsense::fusion
