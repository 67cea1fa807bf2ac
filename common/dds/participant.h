#pragma once
/// A DDS DomainParticipant with our QoS profiles and network discipline, owning the publishers,
/// subscribers and topics its Writers and Readers use.
///
/// QoS comes from deploy/qos/meshsense.xml, loaded with load_XML_profiles_file() before any
/// profile is read; a missing file or profile is an error, never a silent fallback to Fast DDS's
/// built-in defaults (which multicast out of every interface). Transports default to the profile's
/// (shared memory + UDPv4 on loopback, unicast discovery); a config may name other interfaces and
/// peers (a mesh interface, an emulated mission's namespace) or a Discovery Server.

#include <condition_variable>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <vector>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "common/util/config.h"

namespace meshsense::dds {

/// Where and how a participant talks. Read from the `dds:` section of a service config.
struct DdsOptions {
  uint32_t domain_id = 0;
  /// The node this participant speaks for (its per-node topics go to partition "n<node_id>").
  uint32_t node_id = 0;
  std::string profiles_file;  ///< empty: DefaultProfilesFile()
  std::string participant_profile = "meshsense_participant";
  std::string name = "meshsense";
  /// Shared memory between participants of one host (off in emulated missions across nodes).
  bool shm = true;
  /// UDP transport (discovery and data). false: shared memory only, for participants that talk
  /// only to participants of this host that also run without UDP (Fast DDS 2.9 sends user data
  /// over UDP loopback whenever both transports are on, which costs a system call per sample).
  bool udp = true;
  /// Replace the profile's UDP interfaces (whitelist and metatraffic locators), each an address
  /// or a subnet "a.b.c.d/n" standing for this host's address in it; empty: keep.
  std::vector<std::string> interfaces;
  /// How long a participant waits for its `interfaces` to be up before the constructor throws.
  double interface_wait_s = 5.0;
  /// Initial unicast discovery peers, "a.b.c.d" or "a.b.c.d:port"; empty: keep the profile's.
  /// Name only hosts that exist: a packet to an address nobody answers ARP for waits in the
  /// sending socket's buffer until resolution fails (docs/deployment.md, "Addresses by subnet").
  std::vector<std::string> peers;
  /// "a.b.c.d:port" of a Fast DDS Discovery Server (server id 0) to be a client of; empty: none.
  std::string discovery_server;
  /// Same for a backup server (id 1).
  std::string discovery_server_backup;
  /// >= 0: this participant IS Discovery Server `id` (Fast DDS's well-known GUID prefix of that
  /// id), listening on the first of `interfaces` at `discovery_server_port`; it connects to the
  /// servers named above that are not itself, so primary and backup share what they know.
  int discovery_server_id = -1;
  uint16_t discovery_server_port = 11811;
  /// A server's lease [s] (0: the profile's, 300 s). Clients drop a server they have not heard
  /// from for this long and ping it again, which is how they reconnect to a restarted one.
  double discovery_server_lease_s = 0;
  /// Participant ids probed per initial peer address.
  uint32_t max_initial_peers = 48;
  /// DDS Security (issue 8): all paths empty means off.
  std::string security_ca, security_cert, security_key, security_governance, security_permissions;
  /// Certificate revocation list (optional).
  std::string security_crl;

  /// Reads the `dds:` section (validating every key).
  static DdsOptions FromConfig(const Config& dds_section);
};

/// The QoS file: $MESHSENSE_QOS_FILE, else installed share/meshsense/qos/meshsense.xml, else the
/// source tree's deploy/qos/meshsense.xml.
std::string DefaultProfilesFile();
/// Those of `addresses` (IPv4 addresses or subnets) that are not (no address inside) on a network
/// interface that is up and running.
std::vector<std::string> InterfacesNotUp(const std::vector<std::string>& addresses);
/// `interfaces` with every subnet replaced by this host's address in it; those not up (or with no
/// address in the subnet) go to `missing` instead.
std::vector<std::string> ResolveInterfaces(const std::vector<std::string>& interfaces,
                                           std::vector<std::string>* missing);

/// Loads a Fast DDS XML profiles file once per process; throws std::runtime_error when it fails.
void LoadProfiles(const std::string& file);

/// No node: a writer not (yet) discovered, or one outside every node partition.
inline constexpr uint32_t kNoNode = 0xFFFFFFFFu;

/// The node a partition name speaks for: "n<id>" -> id, anything else kNoNode.
uint32_t PartitionNode(const std::string& partition);

class Participant {
 public:
  /// Creates and enables the participant; throws std::runtime_error with a clear message.
  explicit Participant(const DdsOptions& options);
  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  eprosima::fastdds::dds::DomainParticipant* get() const { return participant_; }
  const DdsOptions& options() const { return options_; }

  /// The publisher / subscriber for a partition ("" = default partition).
  eprosima::fastdds::dds::Publisher* publisher(const std::string& partition = "");
  eprosima::fastdds::dds::Subscriber* subscriber(const std::string& partition = "");

  /// The node the writer of a sample speaks for (SampleInfo::sample_identity.writer_guid()): this
  /// participant's own node for its own writers, else the node of the one "n<id>" partition the
  /// remote writer was discovered in (kNoNode when it has none, or several). With DDS Security the
  /// signed permissions let node n publish per-node topics only in "n<n>", so this is the
  /// certificate's node. A writer whose data raced ahead of its discovery callback is waited for
  /// up to `wait_s`.
  uint32_t WriterNode(const eprosima::fastrtps::rtps::GUID_t& writer, double wait_s = 0.05) const;

  /// Remote participants discovered and not (yet) removed: through a Discovery Server, those the
  /// server told this one about; on a server, its clients and the other servers.
  int Participants() const;

  /// Registers the type (once) and returns the topic of that name (created once).
  eprosima::fastdds::dds::Topic* topic(const std::string& name,
                                       eprosima::fastdds::dds::TopicDataType* type_prototype);

 private:
  struct Discovery : eprosima::fastdds::dds::DomainParticipantListener {
    void on_publisher_discovery(eprosima::fastdds::dds::DomainParticipant*,
                                eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) override;
    void on_participant_discovery(
        eprosima::fastdds::dds::DomainParticipant*,
        eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) override;
    mutable std::mutex mutex;
    std::set<eprosima::fastrtps::rtps::GuidPrefix_t> participants;
    std::condition_variable changed;
    std::map<eprosima::fastrtps::rtps::GUID_t, uint32_t> writer_node;
  };

  DdsOptions options_;
  std::unique_ptr<Discovery> discovery_;  // outlives participant_
  eprosima::fastdds::dds::DomainParticipant* participant_ = nullptr;
  std::mutex mutex_;
  std::map<std::string, eprosima::fastdds::dds::Publisher*> publishers_;
  std::map<std::string, eprosima::fastdds::dds::Subscriber*> subscribers_;
  std::map<std::string, eprosima::fastdds::dds::Topic*> topics_;
  std::map<std::string, eprosima::fastdds::dds::TypeSupport> types_;
};

/// Builds the participant QoS that Participant uses (exposed so plain-Fast-DDS comparisons and
/// tests use exactly the same transports and discovery).
eprosima::fastdds::dds::DomainParticipantQos MakeParticipantQos(const DdsOptions& options);

}  // namespace meshsense::dds
