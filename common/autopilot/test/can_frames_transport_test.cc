// The CAN link's read/write code over a socketpair(AF_UNIX, SOCK_SEQPACKET) carrying Linux
// struct can_frame (this kernel has no AF_CAN), the simulator's seqpacket socket path, and a real
// SocketCAN interface when one exists.

#include <linux/can.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>

#include <gtest/gtest.h>

#include "common/autopilot/autopilot_link.h"
#include "common/autopilot/channel.h"

namespace meshsense::autopilot {
namespace {

namespace can = protocol::can;

struct Pair {
  int a = -1, b = -1;
  Pair() {
    int fds[2];
    EXPECT_EQ(socketpair(AF_UNIX, SOCK_SEQPACKET, 0, fds), 0);
    a = fds[0];
    b = fds[1];
  }
  ~Pair() {
    if (b >= 0) close(b);
  }
};

template <class T>
const T* Find(const std::vector<ApEvent>& ev) {
  for (const auto& e : ev)
    if (const T* t = std::get_if<T>(&e)) return t;
  return nullptr;
}

bool WaitReadable(int fd, int ms = 1000) {
  pollfd p{fd, POLLIN, 0};
  return poll(&p, 1, ms) > 0;
}

TEST(CanFramesTransport, LinuxFrameConversion) {
  can::CanFrame f = can::Encode(can::CcTurnRate{5, 0.2, 0.2, 18}, 3);
  struct can_frame lf;
  ToLinux(f, &lf);
  EXPECT_EQ(lf.can_id, 0x223u);
  EXPECT_EQ(lf.len, 8);
  EXPECT_EQ(sizeof lf, 16u);
  const can::CanFrame back = FromLinux(lf);
  EXPECT_EQ(back.id, f.id);
  EXPECT_EQ(back.data, f.data);
  can::CanFrame ext;
  ext.id = 0x1ABCDEF0;
  ext.extended = true;
  ext.rtr = true;
  ToLinux(ext, &lf);
  EXPECT_EQ(lf.can_id, 0x1ABCDEF0u | CAN_EFF_FLAG | CAN_RTR_FLAG);
  EXPECT_TRUE(FromLinux(lf).extended);
  EXPECT_TRUE(FromLinux(lf).rtr);
}

TEST(CanFramesTransport, VehicleFilterMatchesSocketCanSemantics) {
  const std::vector<CanFilter> f = {VehicleFilter(3)};
  EXPECT_TRUE(FilterAccepts(f, can::Encode(can::ApStatus{}, 3)));
  EXPECT_FALSE(FilterAccepts(f, can::Encode(can::ApStatus{}, 4)));
  can::CanFrame ext = can::Encode(can::ApStatus{}, 3);
  ext.extended = true;
  EXPECT_FALSE(FilterAccepts(f, ext)) << "extended frames are not ours";
  can::CanFrame rtr = can::Encode(can::ApStatus{}, 3);
  rtr.rtr = true;
  EXPECT_FALSE(FilterAccepts(f, rtr));
  EXPECT_TRUE(FilterAccepts({}, ext)) << "no filter: everything passes";
}

TEST(CanFramesTransport, LinkOverSocketpairBothWays) {
  Pair sp;
  protocol::LocalFrame frame;
  auto link = MakeCanLink(MakeFdFrameChannel(sp.a, {VehicleFilter(2)}), 2, frame);
  std::string err;
  ASSERT_TRUE(link->Connect(&err)) << err;

  // Autopilot -> gateway: status, position (with altitude from ALT_SPEED), attitude, ack.
  const protocol::Geodetic g = frame.ToGeodetic({250, -120, 100});
  ASSERT_TRUE(WriteCanFrame(sp.b, can::Encode(can::ApAltSpeed{100, 18, 17.5, 0}, 2)));
  ASSERT_TRUE(WriteCanFrame(sp.b, can::Encode(can::ApPosition{g.lat_deg, g.lon_deg}, 2)));
  ASSERT_TRUE(WriteCanFrame(sp.b, can::Encode(can::ApAttitude{0.3, 0, 2 * M_PI - 0.5, 0.17}, 2)));
  can::ApStatus st;
  st.mode = can::Mode::kOffboard;
  st.armed = true;
  st.seq = 7;
  ASSERT_TRUE(WriteCanFrame(sp.b, can::Encode(st, 2)));
  st.seq = 10;  // two status frames lost
  st.mode = can::Mode::kFailsafe;
  ASSERT_TRUE(WriteCanFrame(sp.b, can::Encode(st, 2)));
  ASSERT_TRUE(WriteCanFrame(
      sp.b, can::Encode(can::ApAck{3, can::Msg::kCcSetMode, can::kDenied, can::Mode::kLoiter}, 2)));
  // Another vehicle's frame: dropped by the filter.
  ASSERT_TRUE(WriteCanFrame(sp.b, can::Encode(can::ApStatus{}, 5)));
  ASSERT_TRUE(WaitReadable(sp.a));
  std::vector<ApEvent> ev;
  ASSERT_TRUE(link->Receive(&ev));
  ASSERT_EQ(ev.size(), 6u);
  const auto* pos = Find<ApPosition>(ev);
  ASSERT_NE(pos, nullptr);
  EXPECT_NEAR(pos->p.x_m, 250, 0.02);
  EXPECT_NEAR(pos->p.y_m, -120, 0.02);
  EXPECT_NEAR(pos->p.z_m, 100, 1e-6);
  const auto* att = Find<ApAttitude>(ev);
  ASSERT_NE(att, nullptr);
  EXPECT_NEAR(att->yaw_rad, -0.5, 1e-4) << "heading [0, 2pi) becomes yaw (-pi, pi]";
  EXPECT_NEAR(att->turn_rate_rps, 0.17, 1e-4);
  const auto* hb = Find<ApHeartbeat>(ev);
  ASSERT_NE(hb, nullptr);
  EXPECT_EQ(hb->mode, ApMode::kOffboard);
  EXPECT_EQ(std::get<ApHeartbeat>(ev[4]).mode, ApMode::kFailsafe);
  const auto* ack = Find<ApAck>(ev);
  ASSERT_NE(ack, nullptr);
  EXPECT_EQ(ack->command, ApCommand::kOffboard);
  EXPECT_FALSE(ack->accepted);
  auto counters = link->Counters();
  auto value = [&](const std::string& n) {
    for (const auto& [k, v] : counters)
      if (k == n) return v;
    ADD_FAILURE() << n;
    return uint64_t{0};
  };
  EXPECT_EQ(value("can_filtered"), 1u);
  EXPECT_EQ(value("can_status_gaps"), 2u);

  // Gateway -> autopilot: status, setpoint, loiter (centre + command bound by the check), mode.
  ASSERT_TRUE(link->SendHeartbeat(GatewayActivity::kFlyingPlan, 70000));
  ASSERT_TRUE(link->SendSetpoint({-0.2, -0.35, 18, 1.0}));
  ASSERT_TRUE(link->SendLoiter({{250, -120, 100}, 80, false}));
  ASSERT_TRUE(link->SendOffboard());
  std::vector<can::Message> got;
  can::CanFrame f;
  while (WaitReadable(sp.b, 200) && ReadCanFrame(sp.b, &f) == 1) {
    const auto d = can::Decode(f, 2);
    ASSERT_EQ(d.error, can::DecodeError::kNone) << can::ToText(f);
    got.push_back(d.message);
  }
  ASSERT_EQ(got.size(), 5u);
  EXPECT_EQ(std::get<can::CcStatus>(got[0]).state, 1);
  EXPECT_EQ(std::get<can::CcStatus>(got[0]).plan_epoch, 70000 & 0xFFFF);
  const auto& tr = std::get<can::CcTurnRate>(got[1]);
  EXPECT_NEAR(tr.turn_rate_rps, -0.2, 1e-4);
  EXPECT_NEAR(tr.bank_rad, -0.35, 1e-4);
  const auto& center = std::get<can::CcLoiterCenter>(got[2]);
  const auto& loiter = std::get<can::CcLoiter>(got[3]);
  EXPECT_EQ(loiter.center_check, can::CenterCheck(center));
  EXPECT_TRUE(loiter.counter_clockwise);
  EXPECT_NEAR(loiter.radius_m, 80, 1e-9);
  EXPECT_NEAR(loiter.rel_alt_m, 100, 1e-9);
  const protocol::LocalPoint c = frame.ToLocal({center.lat_deg, center.lon_deg, 0});
  EXPECT_NEAR(c.x_m, 250, 0.02);
  EXPECT_NEAR(c.y_m, -120, 0.02);
  // One sequence counter over command frames: setpoint, loiter, set mode are consecutive.
  EXPECT_EQ(static_cast<uint8_t>(loiter.seq - tr.seq), 1);
  EXPECT_EQ(static_cast<uint8_t>(std::get<can::CcSetMode>(got[4]).seq - loiter.seq), 1);
}

TEST(CanFramesTransport, MalformedPacketsAreCountedAndSkipped) {
  Pair sp;
  protocol::LocalFrame frame;
  auto link = MakeCanLink(MakeFdFrameChannel(sp.a, {}), 1, frame);
  std::string err;
  ASSERT_TRUE(link->Connect(&err));
  // Short, oversized, empty packets; a dlc of 15; a frame with a bad field; then a valid one.
  const uint8_t junk[40] = {1, 2, 3};
  ASSERT_EQ(send(sp.b, junk, 5, 0), 5);
  ASSERT_EQ(send(sp.b, junk, 40, 0), 40);
  ASSERT_EQ(send(sp.b, junk, 0, 0), 0);
  struct can_frame bad_dlc {};
  bad_dlc.can_id = 0x021;
  bad_dlc.len = 15;
  ASSERT_EQ(send(sp.b, &bad_dlc, sizeof bad_dlc, 0), static_cast<ssize_t>(sizeof bad_dlc));
  can::CanFrame bad_mode = can::Encode(can::ApStatus{}, 1);
  bad_mode.data[0] = 99;
  ASSERT_TRUE(WriteCanFrame(sp.b, bad_mode));
  can::CanFrame short_dlc = can::Encode(can::ApStatus{}, 1);
  short_dlc.dlc = 3;
  ASSERT_TRUE(WriteCanFrame(sp.b, short_dlc));
  ASSERT_TRUE(WriteCanFrame(sp.b, can::Encode(can::ApStatus{}, 1)));
  ASSERT_TRUE(WaitReadable(sp.a));
  std::vector<ApEvent> ev;
  ASSERT_TRUE(link->Receive(&ev)) << "malformed packets must not look like a hang-up";
  EXPECT_EQ(ev.size(), 1u);
  uint64_t malformed = 0, out_of_range = 0, wrong_dlc = 0;
  for (const auto& [k, v] : link->Counters()) {
    if (k == "can_malformed") malformed = v;
    if (k == "can_out_of_range") out_of_range = v;
    if (k == "can_wrong_dlc") wrong_dlc = v;
  }
  EXPECT_EQ(malformed, 4u);
  EXPECT_EQ(out_of_range, 1u);
  EXPECT_EQ(wrong_dlc, 1u);
  // The peer closing is a broken link (the gateway reconnects).
  close(sp.b);
  sp.b = -1;
  ASSERT_TRUE(WaitReadable(sp.a));
  EXPECT_FALSE(link->Receive(&ev));
}

TEST(CanFramesTransport, SeqpacketPathConnectsAndReconnects) {
  const std::string dir =
      std::filesystem::temp_directory_path() / ("can_frames_" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/aircraft-1-autopilot";
  std::string err;
  const int listener = ListenSeqpacket(path, &err);
  ASSERT_GE(listener, 0) << err;
  protocol::LocalFrame frame;
  auto link = MakeCanLink(MakeSeqpacketChannel(path, {VehicleFilter(1)}), 1, frame);
  for (int round = 0; round < 2; ++round) {
    SCOPED_TRACE(round);
    ASSERT_TRUE(link->Connect(&err)) << err;
    ASSERT_TRUE(WaitReadable(listener));
    const int peer = accept(listener, nullptr, nullptr);
    ASSERT_GE(peer, 0);
    ASSERT_TRUE(link->SendOffboard());
    ASSERT_TRUE(WaitReadable(peer));
    can::CanFrame f;
    ASSERT_EQ(ReadCanFrame(peer, &f), 1);
    EXPECT_EQ(f.id, can::CanId(can::Msg::kCcSetMode, 1));
    ASSERT_TRUE(WriteCanFrame(peer, can::Encode(can::ApStatus{}, 1)));
    ASSERT_TRUE(WaitReadable(link->fd()));
    std::vector<ApEvent> ev;
    ASSERT_TRUE(link->Receive(&ev));
    EXPECT_EQ(ev.size(), 1u);
    close(peer);
    ASSERT_TRUE(WaitReadable(link->fd()));
    EXPECT_FALSE(link->Receive(&ev));
    link->Disconnect();
  }
  close(listener);
  std::filesystem::remove_all(dir);
}

TEST(CanFramesTransport, RealSocketCanInterface) {
  std::string reason;
  if (!SocketCanAvailable(&reason))
    GTEST_SKIP() << "no SocketCAN in this kernel (" << reason
                 << "); the same frame I/O is tested over a socketpair above";
  const char* iface = std::getenv("MESHSENSE_CAN_INTERFACE");
  if (!iface)
    GTEST_SKIP() << "SocketCAN exists but no interface is named: set MESHSENSE_CAN_INTERFACE "
                    "(e.g. vcan0 after `ip link add vcan0 type vcan && ip link set vcan0 up`)";
  protocol::LocalFrame frame;
  auto a = MakeCanLink(MakeSocketCanChannel(iface, {VehicleFilter(1)}), 1, frame);
  auto b = MakeSocketCanChannel(iface, {});
  ASSERT_TRUE(a->Connect(&reason)) << reason;
  ASSERT_TRUE(b->Open(&reason)) << reason;
  ASSERT_TRUE(b->Write(can::Encode(can::ApStatus{}, 1)));
  ASSERT_TRUE(b->Write(can::Encode(can::ApStatus{}, 2)));  // filtered by the kernel
  ASSERT_TRUE(WaitReadable(a->fd()));
  std::vector<ApEvent> ev;
  ASSERT_TRUE(a->Receive(&ev));
  EXPECT_EQ(ev.size(), 1u);
}

}  // namespace
}  // namespace meshsense::autopilot
