#include <gtest/gtest.h>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>

#include <chrono>
#include <thread>

#include "common/dds/endpoint.h"
#include "common/dds/participant.h"
#include "common/dds/topics.h"

namespace meshsense::dds {
namespace {

namespace fdds = eprosima::fastdds::dds;

std::string QosFile() { return std::string(MESHSENSE_SOURCE_DIR) + "/deploy/qos/meshsense.xml"; }

TEST(QosProfiles, DefaultParticipantIsLoopbackOnlyWithoutMulticast) {
  DdsOptions o;
  o.profiles_file = QosFile();
  auto qos = MakeParticipantQos(o);
  EXPECT_FALSE(qos.transport().use_builtin_transports);
  bool udp_found = false;
  for (const auto& t : qos.transport().user_transports) {
    if (auto udp =
            std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(t)) {
      udp_found = true;
      ASSERT_EQ(udp->interfaceWhiteList.size(), 1u);
      EXPECT_EQ(udp->interfaceWhiteList[0], "127.0.0.1");
    }
  }
  EXPECT_TRUE(udp_found);
  const auto& b = qos.wire_protocol().builtin;
  EXPECT_TRUE(b.metatrafficMulticastLocatorList.empty());
  ASSERT_FALSE(b.metatrafficUnicastLocatorList.empty());
  for (const auto& l : b.metatrafficUnicastLocatorList)
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(l), "127.0.0.1");
  ASSERT_FALSE(b.initialPeersList.empty());
  for (const auto& l : b.initialPeersList)
    EXPECT_EQ(eprosima::fastrtps::rtps::IPLocator::toIPv4string(l), "127.0.0.1");
  EXPECT_TRUE(qos.wire_protocol().default_multicast_locator_list.empty());
}

TEST(QosProfiles, TopicProfilesCarryTheArchitectureQos) {
  DdsOptions o;
  o.profiles_file = QosFile();
  Participant participant(o);
  struct Want {
    const char* topic;
    fdds::ReliabilityQosPolicyKind reliability;
    fdds::DurabilityQosPolicyKind durability;
    int32_t depth;
  };
  for (const Want& w :
       {Want{"VehicleState", fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 1},
        Want{"RssiMeasurement", fdds::BEST_EFFORT_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS,
             64},
        Want{"TargetEstimate", fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS,
             1},
        Want{"Plan", fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS, 1},
        Want{"MeasurementBatch", fdds::RELIABLE_RELIABILITY_QOS, fdds::VOLATILE_DURABILITY_QOS, 64},
        Want{"LinkModel", fdds::RELIABLE_RELIABILITY_QOS, fdds::TRANSIENT_LOCAL_DURABILITY_QOS,
             1}}) {
    SCOPED_TRACE(w.topic);
    fdds::DataWriterQos wq;
    fdds::DataReaderQos rq;
    ASSERT_EQ(participant.publisher()->get_datawriter_qos_from_profile(w.topic, wq),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    ASSERT_EQ(participant.subscriber()->get_datareader_qos_from_profile(w.topic, rq),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    EXPECT_EQ(wq.reliability().kind, w.reliability);
    EXPECT_EQ(rq.reliability().kind, w.reliability);
    EXPECT_EQ(wq.durability().kind, w.durability);
    EXPECT_EQ(rq.durability().kind, w.durability);
    EXPECT_EQ(wq.history().kind, fdds::KEEP_LAST_HISTORY_QOS);
    EXPECT_EQ(wq.history().depth, w.depth);
    EXPECT_EQ(rq.history().depth, w.depth);
  }
}

// The planners' readers of what crosses the mesh from the ground station are best effort
// (deploy/qos/meshsense.xml explains why), and still match the reliable, transient-local writers
// that the console, the recorder and outside peers read with the topic's own profile.
TEST(QosProfiles, PlannersReadEstimatesAndLinkModelsBestEffortFromReliableWriters) {
  DdsOptions o;
  o.profiles_file = QosFile();
  o.domain_id = 203;
  o.shm = false;
  Participant ground(o), aircraft(o);
  for (const char* name : {"TargetEstimate_planner", "LinkModel_planner"}) {
    SCOPED_TRACE(name);
    fdds::DataReaderQos rq;
    ASSERT_EQ(aircraft.subscriber()->get_datareader_qos_from_profile(name, rq),
              eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK);
    EXPECT_EQ(rq.reliability().kind, fdds::BEST_EFFORT_RELIABILITY_QOS);
    EXPECT_EQ(rq.durability().kind, fdds::VOLATILE_DURABILITY_QOS);
    EXPECT_EQ(rq.history().depth, 1);
  }
  Writer<msg::TargetEstimate> w(ground);
  Reader<msg::TargetEstimate> r(aircraft, EndpointOptions::Profile("TargetEstimate_planner"));
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while ((w.Matched() < 1 || r.Matched() < 1) && std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  ASSERT_EQ(w.Matched(), 1) << "the best-effort reader did not match the reliable writer";
  msg::TargetEstimate e, got;
  e.emitter_id(7);
  bool seen = false;
  // Best effort on loopback: write until one arrives (each write is a fresh, complete estimate).
  for (int i = 0; i < 250 && !seen; ++i) {
    w.Write(e);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    while (r.Take(got)) seen = seen || got.emitter_id() == 7;
  }
  EXPECT_TRUE(seen);
}

TEST(QosProfiles, MissingFileOrProfileIsAnError) {
  DdsOptions o;
  o.profiles_file = "/nonexistent/meshsense.xml";
  EXPECT_THROW(MakeParticipantQos(o), std::runtime_error);
  o.profiles_file = QosFile();
  o.participant_profile = "no_such_profile";
  try {
    MakeParticipantQos(o);
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_profile"), std::string::npos);
  }
}

TEST(QosProfiles, ConfiguredInterfacesReplaceLoopback) {
  DdsOptions o;
  o.profiles_file = QosFile();
  o.interfaces = {"198.18.0.1"};
  o.peers = {"198.18.0.2", "198.18.0.3:7412"};
  o.shm = false;
  auto qos = MakeParticipantQos(o);
  ASSERT_EQ(qos.transport().user_transports.size(), 1u);
  auto udp = std::dynamic_pointer_cast<eprosima::fastdds::rtps::UDPv4TransportDescriptor>(
      qos.transport().user_transports[0]);
  ASSERT_TRUE(udp);
  EXPECT_EQ(udp->interfaceWhiteList, std::vector<std::string>{"198.18.0.1"});
  const auto& b = qos.wire_protocol().builtin;
  ASSERT_EQ(b.initialPeersList.size(), 2u);
  EXPECT_EQ(b.initialPeersList.begin()->port, 0u);
  EXPECT_EQ((++b.initialPeersList.begin())->port, 7412u);
  EXPECT_TRUE(b.metatrafficMulticastLocatorList.empty());
}

// A participant whose whitelisted interface is not up would be created deaf (Fast DDS filters the
// interface out for good): it must refuse to start instead, so that its supervisor retries.
TEST(QosProfiles, ParticipantRefusesAnInterfaceThatIsNotUp) {
  EXPECT_TRUE(InterfacesNotUp({"127.0.0.1"}).empty());
  // 198.18.255.254: benchmarking space, on no interface of this machine or test namespace.
  EXPECT_EQ(InterfacesNotUp({"127.0.0.1", "198.18.255.254"}),
            std::vector<std::string>{"198.18.255.254"});
  DdsOptions o;
  o.profiles_file = QosFile();
  o.domain_id = 201;
  o.interfaces = {"198.18.255.254"};
  o.interface_wait_s = 0.0;
  try {
    Participant p(o);
    FAIL() << "created a participant on an interface that is not up";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("198.18.255.254"), std::string::npos) << e.what();
  }
  o.interfaces = {"127.0.0.1"};
  EXPECT_NO_THROW(Participant p2(o));
}

// Addresses by subnet (docs/deployment.md): a node whose address is assigned at start names the
// subnet it is in, and binds to its address there.
TEST(QosProfiles, AnInterfaceSubnetIsOurAddressInIt) {
  std::vector<std::string> missing;
  EXPECT_EQ(ResolveInterfaces({"127.0.0.0/8", "127.0.0.1"}, &missing),
            (std::vector<std::string>{"127.0.0.1", "127.0.0.1"}));
  EXPECT_TRUE(missing.empty());
  EXPECT_TRUE(ResolveInterfaces({"198.18.254.0/24"}, &missing).empty());
  EXPECT_EQ(missing, std::vector<std::string>{"198.18.254.0/24"});
  EXPECT_EQ(InterfacesNotUp({"127.0.0.0/8", "198.18.254.0/24"}),
            std::vector<std::string>{"198.18.254.0/24"});
  DdsOptions o;
  o.profiles_file = QosFile();
  o.shm = false;
  o.interfaces = {"127.0.0.0/8"};
  o.domain_id = 202;
  o.interface_wait_s = 0.0;
  EXPECT_NO_THROW(Participant p(o));
  // With no address of ours in it, the participant refuses to start, naming the subnet.
  o.interfaces = {"198.18.254.0/24"};
  try {
    Participant p(o);
    FAIL() << "created a participant with no address in its interface subnet";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("198.18.254.0/24"), std::string::npos) << e.what();
  }
}

TEST(QosProfiles, AnInterfaceThatIsNeitherAnAddressNorASubnetIsAConfigError) {
  auto error = [](const std::string& yaml) -> std::string {
    try {
      DdsOptions::FromConfig(Config::FromString(yaml, "node.yaml"));
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(error("interfaces: [198.18.100.0/24, 198.18.0.1]\n"), "");
  for (const char* bad : {"198.18.100.5/24", "198.18.100.0/33", "eth0"})
    EXPECT_NE(error(std::string("interfaces: [") + bad + "]\n").find("neither an IPv4 address"),
              std::string::npos)
        << bad;
}

}  // namespace
}  // namespace meshsense::dds
