#include "common/util/address.h"

#include <arpa/inet.h>
#include <ifaddrs.h>
#include <net/if.h>
#include <netinet/in.h>

#include <cstdlib>

namespace meshsense {

bool IsIpv4Address(const std::string& text) {
  in_addr a{};
  return inet_pton(AF_INET, text.c_str(), &a) == 1;
}

std::string FormatIpv4(uint32_t address) {
  in_addr a{};
  a.s_addr = htonl(address);
  char buf[INET_ADDRSTRLEN] = {};
  return inet_ntop(AF_INET, &a, buf, sizeof buf) ? buf : "";
}

std::optional<Ipv4Subnet> ParseSubnet(const std::string& text) {
  const auto slash = text.find('/');
  if (slash == std::string::npos) return std::nullopt;
  in_addr a{};
  if (inet_pton(AF_INET, text.substr(0, slash).c_str(), &a) != 1) return std::nullopt;
  const std::string bits = text.substr(slash + 1);
  if (bits.empty() || bits.size() > 2 || bits.find_first_not_of("0123456789") != std::string::npos)
    return std::nullopt;
  const int prefix = std::atoi(bits.c_str());
  if (prefix > 32) return std::nullopt;
  const uint32_t mask = prefix == 0 ? 0 : ~uint32_t{0} << (32 - prefix);
  const uint32_t network = ntohl(a.s_addr);
  if (network & ~mask) return std::nullopt;  // host bits set: a typo for an address, or the mask
  return Ipv4Subnet{network, prefix};
}

std::vector<std::string> LocalIpv4Addresses() {
  std::vector<std::string> out;
  struct ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return out;
  for (auto* i = list; i; i = i->ifa_next) {
    if (!i->ifa_addr || i->ifa_addr->sa_family != AF_INET) continue;
    if (!(i->ifa_flags & IFF_UP) || !(i->ifa_flags & IFF_RUNNING)) continue;
    const auto* in = reinterpret_cast<const sockaddr_in*>(i->ifa_addr);
    out.push_back(FormatIpv4(ntohl(in->sin_addr.s_addr)));
  }
  freeifaddrs(list);
  return out;
}

std::string AddressIn(const Ipv4Subnet& subnet, const std::vector<std::string>& local) {
  const uint32_t mask = subnet.prefix == 0 ? 0 : ~uint32_t{0} << (32 - subnet.prefix);
  for (const auto& a : local) {
    in_addr x{};
    if (inet_pton(AF_INET, a.c_str(), &x) == 1 && (ntohl(x.s_addr) & mask) == subnet.network)
      return a;
  }
  return "";
}

}  // namespace meshsense
