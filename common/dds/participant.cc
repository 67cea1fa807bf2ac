#include "common/dds/participant.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <set>
#include <sstream>
#include <stdexcept>
#include <thread>

#include <fastdds/rtps/transport/UDPv4TransportDescriptor.h>
#include <fastdds/rtps/transport/shared_mem/SharedMemTransportDescriptor.h>
#include <fastrtps/utils/IPLocator.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

#include "common/util/address.h"

namespace meshsense::dds {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastdds::rtps;
using eprosima::fastrtps::rtps::IPLocator;
using eprosima::fastrtps::rtps::Locator_t;

DdsOptions DdsOptions::FromConfig(const Config& c) {
  DdsOptions o;
  o.domain_id = c.GetInRange<uint32_t>("domain_id", 0, 0, 232);
  o.profiles_file = c.Get<std::string>("profiles_file", "");
  o.participant_profile = c.Get<std::string>("participant_profile", o.participant_profile);
  o.shm = c.Get<bool>("shm", true);
  o.udp = c.Get<bool>("udp", true);
  if (!o.udp && !o.shm) c.Fail("udp", "cannot be false while shm is false too: no transport left");
  o.interfaces = c.GetList<std::string>("interfaces", {});
  o.peers = c.GetList<std::string>("peers", {});
  o.interface_wait_s = c.GetInRange<double>("interface_wait_s", o.interface_wait_s, 0.0, 600.0);
  o.discovery_server = c.Get<std::string>("discovery_server", "");
  o.discovery_server_backup = c.Get<std::string>("discovery_server_backup", "");
  // The servers' port when an address names none. Being a server is meshsense-discovery's
  // `discovery:` section, not a `dds:` key any service could set.
  o.discovery_server_port =
      c.GetInRange<uint16_t>("discovery_server_port", o.discovery_server_port, 1, 65535);
  o.max_initial_peers = c.GetInRange<uint32_t>("max_initial_peers", 48, 1, 120);
  auto s = c.Section("security");
  o.security_ca = s.Get<std::string>("ca", "");
  o.security_cert = s.Get<std::string>("certificate", "");
  o.security_key = s.Get<std::string>("private_key", "");
  o.security_governance = s.Get<std::string>("governance", "");
  o.security_permissions = s.Get<std::string>("permissions", "");
  o.security_crl = s.Get<std::string>("crl", "");
  const bool any = !o.security_ca.empty() || !o.security_cert.empty() || !o.security_key.empty() ||
                   !o.security_governance.empty() || !o.security_permissions.empty();
  if (any) {
    for (const auto& [key, value] :
         {std::pair<const char*, const std::string*>{"ca", &o.security_ca},
          {"certificate", &o.security_cert},
          {"private_key", &o.security_key},
          {"governance", &o.security_governance},
          {"permissions", &o.security_permissions}}) {
      if (value->empty()) s.Fail(key, "is required when DDS Security is configured");
      if (!std::filesystem::exists(*value))
        s.Fail(key, "names a file that does not exist: " + *value);
    }
    if (!o.security_crl.empty() && !std::filesystem::exists(o.security_crl))
      s.Fail("crl", "names a file that does not exist: " + o.security_crl);
  }
  // An interface is an address or the subnet the node's address is in (assigned at start).
  for (const auto& a : o.interfaces)
    if (!IPLocator::isIPv4(a) && !ParseSubnet(a))
      c.Fail("interfaces", "'" + a + "' is neither an IPv4 address nor a subnet a.b.c.d/n");
  return o;
}

std::string DefaultProfilesFile() {
  if (const char* env = std::getenv("MESHSENSE_QOS_FILE"); env && *env) return env;
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    for (fs::path cand : {exe.parent_path() / "../share/meshsense/qos/meshsense.xml",
                          exe.parent_path() / "../../deploy/qos/meshsense.xml"}) {
      if (fs::exists(cand, ec)) return fs::weakly_canonical(cand, ec).string();
    }
  }
#ifdef MESHSENSE_SOURCE_DIR
  return std::string(MESHSENSE_SOURCE_DIR) + "/deploy/qos/meshsense.xml";
#else
  return "/etc/meshsense/qos/meshsense.xml";
#endif
}

void LoadProfiles(const std::string& file) {
  static std::mutex mutex;
  static std::set<std::string> loaded;
  std::lock_guard<std::mutex> lock(mutex);
  if (loaded.count(file)) return;
  if (!std::filesystem::exists(file))
    throw std::runtime_error("DDS QoS profiles file '" + file + "' does not exist");
  auto rc = fdds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(file);
  if (rc != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
    throw std::runtime_error("DDS QoS profiles file '" + file + "' did not load (invalid XML?)");
  loaded.insert(file);
}

namespace {

Locator_t UdpLocator(const std::string& spec, uint32_t default_port) {
  Locator_t loc;
  loc.kind = LOCATOR_KIND_UDPv4;
  std::string ip = spec;
  uint32_t port = default_port;
  if (auto colon = spec.find(':'); colon != std::string::npos) {
    ip = spec.substr(0, colon);
    port = static_cast<uint32_t>(std::stoul(spec.substr(colon + 1)));
  }
  if (!IPLocator::isIPv4(ip))
    throw std::runtime_error("'" + spec + "' is not an IPv4 address[:port]");
  IPLocator::setIPv4(loc, ip);
  loc.port = port;
  return loc;
}

// Well-known GUID prefix of `fastdds discovery -i <id>`: "44.53.<id>.5f.45.50.52.4f.53.49.4d.41".
std::string ServerPrefix(int id) {
  char hex[3];
  std::snprintf(hex, sizeof hex, "%02x", id & 0xff);
  return std::string("44.53.") + hex + ".5f.45.50.52.4f.53.49.4d.41";
}

void AddServer(fdds::DomainParticipantQos& qos, const std::string& spec, int id, uint16_t port) {
  eprosima::fastrtps::rtps::RemoteServerAttributes server;
  server.ReadguidPrefix(ServerPrefix(id).c_str());
  server.metatrafficUnicastLocatorList.push_back(UdpLocator(spec, port));
  qos.wire_protocol().builtin.discovery_config.m_DiscoveryServers.push_back(server);
}

}  // namespace

fdds::DomainParticipantQos MakeParticipantQos(const DdsOptions& o) {
  LoadProfiles(o.profiles_file.empty() ? DefaultProfilesFile() : o.profiles_file);
  fdds::DomainParticipantQos qos;
  if (fdds::DomainParticipantFactory::get_instance()->get_participant_qos_from_profile(
          o.participant_profile, qos) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
    throw std::runtime_error("DDS participant profile '" + o.participant_profile +
                             "' is not in the QoS profiles file");
  qos.name(o.name);
  const bool custom_net = !o.interfaces.empty() || !o.peers.empty() || !o.shm;
  if (!o.udp) {
    // Shared memory only: discovery and data stay on this host.
    auto& t = qos.transport();
    t.use_builtin_transports = false;
    t.user_transports.clear();
    auto shm = std::make_shared<rtps::SharedMemTransportDescriptor>();
    // Room for bursts (defaults: 512 kB, 512 messages): a reader descheduled for a few
    // milliseconds must not make a fast writer drop samples.
    shm->segment_size(4 * 1024 * 1024);
    shm->port_queue_capacity(8192);
    t.user_transports.push_back(shm);
    auto& b = qos.wire_protocol().builtin;
    b.metatrafficUnicastLocatorList.clear();
    b.metatrafficMulticastLocatorList.clear();
    b.initialPeersList.clear();
  } else if (custom_net) {
    // Rebuild transports: SHM (optional) + UDPv4 bound to the named interfaces only.
    std::vector<std::string> ifaces =
        o.interfaces.empty() ? std::vector<std::string>{"127.0.0.1"} : o.interfaces;
    auto& t = qos.transport();
    t.use_builtin_transports = false;
    t.user_transports.clear();
    if (o.shm) t.user_transports.push_back(std::make_shared<rtps::SharedMemTransportDescriptor>());
    auto udp = std::make_shared<rtps::UDPv4TransportDescriptor>();
    udp->interfaceWhiteList = ifaces;
    udp->maxInitialPeersRange = o.max_initial_peers;
    t.user_transports.push_back(udp);
    auto& b = qos.wire_protocol().builtin;
    b.metatrafficUnicastLocatorList.clear();
    b.metatrafficMulticastLocatorList.clear();
    for (const auto& ip : ifaces) b.metatrafficUnicastLocatorList.push_back(UdpLocator(ip, 0));
    if (!o.peers.empty()) {
      b.initialPeersList.clear();
      for (const auto& p : o.peers) b.initialPeersList.push_back(UdpLocator(p, 0));
    }
  } else {
    for (auto& d : qos.transport().user_transports)
      if (auto udp = std::dynamic_pointer_cast<rtps::UDPv4TransportDescriptor>(d))
        udp->maxInitialPeersRange = o.max_initial_peers;
  }
  if (!o.shm && o.discovery_server_id < 0) {
    // Without shared memory nothing needs the host part of the GUID prefix, and Fast DDS's
    // default (host id + process id) collides when processes run in PID namespaces of their own
    // (every one is PID 1): participants taken for one another lose each other's data. A random
    // prefix (after eProsima's vendor id) is unique wherever the process runs.
    auto& prefix = qos.wire_protocol().prefix;
    prefix.value[0] = 0x01;
    prefix.value[1] = 0x0f;
    std::random_device rd;
    for (size_t i = 2; i < prefix.size; ++i) prefix.value[i] = static_cast<uint8_t>(rd() & 0xff);
  }
  if (o.discovery_server_id >= 0) {
    if (o.interfaces.empty())
      throw std::invalid_argument(
          "a Discovery Server needs `interfaces`: the address it listens on");
    // A server (docs/deployment.md "Discovery Server"): its well-known prefix, its well-known
    // port on its own address; clients need nothing else to find it.
    auto& b = qos.wire_protocol().builtin;
    b.discovery_config.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::SERVER;
    std::istringstream(ServerPrefix(o.discovery_server_id)) >> qos.wire_protocol().prefix;
    b.metatrafficUnicastLocatorList.clear();
    b.metatrafficUnicastLocatorList.push_back(
        UdpLocator(o.interfaces.front(), o.discovery_server_port));
    b.initialPeersList.clear();
    if (o.discovery_server_lease_s > 0) {
      b.discovery_config.leaseDuration = eprosima::fastrtps::Duration_t(o.discovery_server_lease_s);
      if (b.discovery_config.leaseDuration_announcementperiod >= b.discovery_config.leaseDuration)
        b.discovery_config.leaseDuration_announcementperiod =
            eprosima::fastrtps::Duration_t(o.discovery_server_lease_s / 4);
    }
    // The other server(s): a server is a client of its peers, so each knows every participant
    // even if one reached only the other.
    if (!o.discovery_server.empty() && o.discovery_server_id != 0)
      AddServer(qos, o.discovery_server, 0, o.discovery_server_port);
    if (!o.discovery_server_backup.empty() && o.discovery_server_id != 1)
      AddServer(qos, o.discovery_server_backup, 1, o.discovery_server_port);
  } else if (!o.discovery_server.empty()) {
    auto& dc = qos.wire_protocol().builtin.discovery_config;
    dc.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
    AddServer(qos, o.discovery_server, 0, o.discovery_server_port);
    if (!o.discovery_server_backup.empty())
      AddServer(qos, o.discovery_server_backup, 1, o.discovery_server_port);
    qos.wire_protocol().builtin.initialPeersList.clear();
  }
  if (!o.security_ca.empty()) {
    auto& p = qos.properties().properties();
    auto file = [](const std::string& f) {
      return "file://" + std::filesystem::absolute(f).string();
    };
    p.emplace_back("dds.sec.auth.plugin", "builtin.PKI-DH");
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_ca", file(o.security_ca));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_certificate", file(o.security_cert));
    p.emplace_back("dds.sec.auth.builtin.PKI-DH.private_key", file(o.security_key));
    if (!o.security_crl.empty())
      p.emplace_back("dds.sec.auth.builtin.PKI-DH.identity_crl", file(o.security_crl));
    p.emplace_back("dds.sec.access.plugin", "builtin.Access-Permissions");
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions_ca", file(o.security_ca));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.governance",
                   file(o.security_governance));
    p.emplace_back("dds.sec.access.builtin.Access-Permissions.permissions",
                   file(o.security_permissions));
    p.emplace_back("dds.sec.crypto.plugin", "builtin.AES-GCM-GMAC");
  }
  return qos;
}

uint32_t PartitionNode(const std::string& partition) {
  if (partition.size() < 2 || partition.size() > 11 || partition[0] != 'n') return kNoNode;
  uint64_t id = 0;
  for (size_t i = 1; i < partition.size(); ++i) {
    if (partition[i] < '0' || partition[i] > '9') return kNoNode;
    id = id * 10 + static_cast<uint64_t>(partition[i] - '0');
  }
  return id < kNoNode ? static_cast<uint32_t>(id) : kNoNode;
}

void Participant::Discovery::on_publisher_discovery(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::WriterDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::WriterDiscoveryInfo::DISCOVERY_STATUS;
  const auto guid = info.info.guid();
  {
    std::lock_guard<std::mutex> lock(mutex);
    if (info.status == Status::REMOVED_WRITER) {
      writer_node.erase(guid);
    } else {
      uint32_t node = kNoNode;
      int nodes = 0;
      for (const std::string& name : info.info.m_qos.m_partition.getNames()) {
        const uint32_t n = PartitionNode(name);
        if (n != kNoNode && (nodes == 0 || n != node)) {
          node = n;
          ++nodes;
        }
      }
      writer_node[guid] = nodes == 1 ? node : kNoNode;
    }
  }
  changed.notify_all();
}

void Participant::Discovery::on_participant_discovery(
    fdds::DomainParticipant*, eprosima::fastrtps::rtps::ParticipantDiscoveryInfo&& info) {
  using Status = eprosima::fastrtps::rtps::ParticipantDiscoveryInfo::DISCOVERY_STATUS;
  std::lock_guard<std::mutex> lock(mutex);
  const auto& prefix = info.info.m_guid.guidPrefix;
  if (info.status == Status::DISCOVERED_PARTICIPANT ||
      info.status == Status::CHANGED_QOS_PARTICIPANT)
    participants.insert(prefix);
  else
    participants.erase(prefix);  // removed, dropped (lease expired) or ignored
}

int Participant::Participants() const {
  std::lock_guard<std::mutex> lock(discovery_->mutex);
  return static_cast<int>(discovery_->participants.size());
}

uint32_t Participant::WriterNode(const eprosima::fastrtps::rtps::GUID_t& writer,
                                 double wait_s) const {
  if (writer.guidPrefix == participant_->guid().guidPrefix) return options_.node_id;
  std::unique_lock<std::mutex> lock(discovery_->mutex);
  auto found = [&] { return discovery_->writer_node.count(writer) > 0; };
  if (!found() && wait_s > 0)
    discovery_->changed.wait_for(lock, std::chrono::duration<double>(wait_s), found);
  auto it = discovery_->writer_node.find(writer);
  return it == discovery_->writer_node.end() ? kNoNode : it->second;
}

std::vector<std::string> InterfacesNotUp(const std::vector<std::string>& addresses) {
  std::vector<std::string> missing;
  ResolveInterfaces(addresses, &missing);
  return missing;
}

std::vector<std::string> ResolveInterfaces(const std::vector<std::string>& interfaces,
                                           std::vector<std::string>* missing) {
  const std::vector<std::string> local = LocalIpv4Addresses();
  std::vector<std::string> resolved;
  missing->clear();
  for (const auto& i : interfaces) {
    const auto net = ParseSubnet(i);
    const std::string address =
        net ? AddressIn(*net, local)
            : (std::find(local.begin(), local.end(), i) != local.end() ? i : "");
    if (address.empty())
      missing->push_back(i);
    else
      resolved.push_back(address);
  }
  return resolved;
}

Participant::Participant(const DdsOptions& options)
    : options_(options), discovery_(std::make_unique<Discovery>()) {
  // Fast DDS drops a whitelisted interface that is down when the participant is created and never
  // takes it back ("All whitelist interfaces were filtered out"): a service started while its
  // radio link is down would stay deaf and mute for its whole life. So wait for the interfaces a
  // little, then fail: the service exits and its supervisor (systemd, meshsense-mission) starts
  // it again with backoff (docs/operations.md, "Started while the link was down").
  // A subnet among the interfaces stands for this host's address in it (docs/deployment.md,
  // "Addresses by subnet"): it is resolved here, once the interface is up.
  if (!options_.interfaces.empty()) {
    const auto deadline =
        std::chrono::steady_clock::now() + std::chrono::duration<double>(options_.interface_wait_s);
    std::vector<std::string> missing;
    auto resolved = ResolveInterfaces(options_.interfaces, &missing);
    while (!missing.empty() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(200));  // polling the interface state
      resolved = ResolveInterfaces(options_.interfaces, &missing);
    }
    if (!missing.empty()) {
      std::string list;
      for (const auto& m : missing) list += (list.empty() ? "" : ", ") + m;
      throw std::runtime_error("DDS interface address " + list +
                               " is not on an interface that is up (waited " +
                               std::to_string(options_.interface_wait_s) + " s)");
    }
    options_.interfaces = resolved;
  }
  auto qos = MakeParticipantQos(options_);
  // The listener only hears discovery (no status): readers' and writers' events stay theirs.
  participant_ = fdds::DomainParticipantFactory::get_instance()->create_participant(
      options_.domain_id, qos, discovery_.get(), fdds::StatusMask::none());
  if (!participant_)
    throw std::runtime_error("cannot create the DDS participant on domain " +
                             std::to_string(options_.domain_id) +
                             " (transports, security files or discovery server invalid?)");
}

Participant::~Participant() {
  if (!participant_) return;
  participant_->set_listener(nullptr);
  participant_->delete_contained_entities();
  fdds::DomainParticipantFactory::get_instance()->delete_participant(participant_);
}

fdds::Publisher* Participant::publisher(const std::string& partition) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = publishers_.find(partition);
  if (it != publishers_.end()) return it->second;
  fdds::PublisherQos qos = fdds::PUBLISHER_QOS_DEFAULT;
  if (!partition.empty()) qos.partition().push_back(partition.c_str());
  auto* p = participant_->create_publisher(qos);
  if (!p) throw std::runtime_error("cannot create a DDS publisher (partition '" + partition + "')");
  publishers_[partition] = p;
  return p;
}

fdds::Subscriber* Participant::subscriber(const std::string& partition) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = subscribers_.find(partition);
  if (it != subscribers_.end()) return it->second;
  fdds::SubscriberQos qos = fdds::SUBSCRIBER_QOS_DEFAULT;
  if (!partition.empty()) qos.partition().push_back(partition.c_str());
  auto* s = participant_->create_subscriber(qos);
  if (!s)
    throw std::runtime_error("cannot create a DDS subscriber (partition '" + partition + "')");
  subscribers_[partition] = s;
  return s;
}

fdds::Topic* Participant::topic(const std::string& name, fdds::TopicDataType* type_prototype) {
  std::lock_guard<std::mutex> lock(mutex_);
  auto it = topics_.find(name);
  const std::string type_name = type_prototype->getName();
  if (it != topics_.end()) {
    delete type_prototype;
    if (it->second->get_type_name() != type_name)
      throw std::runtime_error("topic '" + name + "' already exists with type " +
                               it->second->get_type_name());
    return it->second;
  }
  if (!types_.count(type_name)) {
    fdds::TypeSupport ts(type_prototype);
    if (ts.register_type(participant_) != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK)
      throw std::runtime_error("cannot register DDS type " + type_name);
    types_.emplace(type_name, ts);
  } else {
    delete type_prototype;
  }
  auto* t = participant_->create_topic(name, type_name, fdds::TOPIC_QOS_DEFAULT);
  if (!t) throw std::runtime_error("cannot create DDS topic '" + name + "'");
  topics_[name] = t;
  return t;
}

}  // namespace meshsense::dds
