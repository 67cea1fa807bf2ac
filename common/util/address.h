#pragma once
/// IPv4 addresses given as a subnet (docs/deployment.md, "Addresses by subnet"): a node whose
/// address is assigned at start (a container engine's IPAM, DHCP on the mesh) names the subnet it
/// is in instead of its address.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace meshsense {

struct Ipv4Subnet {
  uint32_t network = 0;  ///< host byte order, host bits zero
  int prefix = 32;
};

/// "a.b.c.d/n" (0 <= n <= 32, host bits zero); nullopt for anything else, a plain address too.
std::optional<Ipv4Subnet> ParseSubnet(const std::string& text);
/// True for a dotted-quad IPv4 address.
bool IsIpv4Address(const std::string& text);
/// "a.b.c.d" of a host-order address.
std::string FormatIpv4(uint32_t address);

/// This host's IPv4 addresses on interfaces that are up and running, in interface order.
std::vector<std::string> LocalIpv4Addresses();
/// The first of `local` inside `subnet`, or "".
std::string AddressIn(const Ipv4Subnet& subnet, const std::vector<std::string>& local);

}  // namespace meshsense
