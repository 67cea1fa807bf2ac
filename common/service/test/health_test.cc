// Health counters reach ServiceHealth whole: every counter a service creates fits the sample's
// bound (idl/health.idl), including the gateway's full set, which outgrew the old bound of 32.

#include <gtest/gtest.h>

#include "common/service/health.h"

namespace meshsense {
namespace {

// Every counter the gateway can create with a MAVLink link (docs/operations.md): its core's, the
// node's, the link gauges and every event kind, plus the validation kinds of the inputs it reads.
const char* const kGatewayCounters[] = {"plans_accepted",
                                        "plans_rejected",
                                        "setpoints_sent",
                                        "setpoints_rejected",
                                        "loiter_commands",
                                        "offboard_requests",
                                        "autopilot_heartbeats",
                                        "autopilot_silent",
                                        "reconnects",
                                        "command_nacks",
                                        "command_timeouts",
                                        "state_write_failures",
                                        "connect_failures",
                                        "mav_frames",
                                        "mav_crc_errors",
                                        "mav_unknown_msgid",
                                        "mav_bad_length",
                                        "mav_bad_flags",
                                        "mav_bytes_skipped",
                                        "mav_seq_gaps",
                                        "mav_send_failures",
                                        "mav_foreign_frames",
                                        "mav_bad_values",
                                        "mav_udp_rejected",
                                        "mav_udp_peer_changes",
                                        "setpoint_out_of_limits",
                                        "setpoint_non_finite",
                                        "plan_out_of_order",
                                        "plan_out_of_limits",
                                        "plan_malformed",
                                        "plan_expired",
                                        "loiter_timeout",
                                        "loiter_no_position",
                                        "link_broken",
                                        "connect_failed",
                                        "command_nack",
                                        "rejected_foreign",
                                        "rejected_plan_vehicle",
                                        "rejected_plan_dt",
                                        "rejected_plan_steps",
                                        "rejected_plan_turn_rate",
                                        "rejected_plan_value",
                                        "rejected_plan_stamp"};

TEST(Health, EveryCounterOfTheGatewayReachesTheSample) {
  Health h;
  for (const char* name : kGatewayCounters) h.Counter(name) += 3;
  const size_t n = std::size(kGatewayCounters);
  ASSERT_GT(n, 32u);  // more than the old bound
  msg::ServiceHealth s;
  h.FillCounters(&s);
  ASSERT_EQ(s.counters().size(), n);
  for (size_t i = 0; i < n; ++i) {  // in creation order, with their values
    EXPECT_EQ(s.counters()[i].name(), kGatewayCounters[i]);
    EXPECT_EQ(s.counters()[i].value(), 3u);
  }
}

TEST(Health, PastTheBoundNewNamesCountInOverflowAndNothingIsLost) {
  Health h;
  for (size_t i = 0; i < kMaxCounters + 40; ++i) h.Counter("c" + std::to_string(i))++;
  msg::ServiceHealth s;
  h.FillCounters(&s);
  ASSERT_EQ(s.counters().size(), kMaxCounters);
  EXPECT_EQ(s.counters().back().name(), "counters_overflow");
  EXPECT_EQ(s.counters().back().value(), 41u);  // c255 .. c295
  EXPECT_EQ(h.Value("c254"), 1u);
  EXPECT_EQ(h.Value("c255"), 0u);  // not a counter of its own
  uint64_t total = 0;
  for (const auto& c : s.counters()) total += c.value();
  EXPECT_EQ(total, kMaxCounters + 40);
}

TEST(Health, NamesAreCutTo31CharactersAndStayOneCounter) {
  Health h;
  const std::string longer(40, 'x');
  h.Counter(longer)++;
  h.Counter(longer.substr(0, 35))++;  // the same first 31 characters: the same counter
  EXPECT_EQ(h.Value(longer), 2u);
  msg::ServiceHealth s;
  h.FillCounters(&s);
  ASSERT_EQ(s.counters().size(), 1u);
  EXPECT_EQ(s.counters()[0].name(), std::string(31, 'x'));
}

}  // namespace
}  // namespace meshsense
