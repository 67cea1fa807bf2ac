#include "common/util/address.h"

#include <gtest/gtest.h>

namespace meshsense {
namespace {

TEST(Address, SubnetsParseOnlyWithTheirHostBitsZero) {
  auto s = ParseSubnet("198.18.100.0/24");
  ASSERT_TRUE(s);
  EXPECT_EQ(s->prefix, 24);
  EXPECT_EQ(FormatIpv4(s->network), "198.18.100.0");
  EXPECT_TRUE(ParseSubnet("0.0.0.0/0"));
  EXPECT_TRUE(ParseSubnet("198.18.100.7/32"));
  for (const char* bad : {"198.18.100.1/24", "198.18.100.0", "198.18.100.0/", "198.18.100.0/33",
                          "198.18.100.0/-1", "198.18.100.0/2a", "eth0/24", "198.18.100/24"})
    EXPECT_FALSE(ParseSubnet(bad)) << bad;
  EXPECT_TRUE(IsIpv4Address("198.18.100.10"));
  EXPECT_FALSE(IsIpv4Address("198.18.100.0/24"));
}

TEST(Address, OurAddressInASubnetIsTheFirstLocalOneInside) {
  const std::vector<std::string> local = {"127.0.0.1", "10.1.2.3", "198.18.100.12",
                                          "198.18.100.13"};
  EXPECT_EQ(AddressIn(*ParseSubnet("198.18.100.0/24"), local), "198.18.100.12");
  EXPECT_EQ(AddressIn(*ParseSubnet("198.18.0.0/15"), local), "198.18.100.12");
  EXPECT_EQ(AddressIn(*ParseSubnet("198.18.101.0/24"), local), "");
  // Loopback is always up here.
  EXPECT_EQ(AddressIn(*ParseSubnet("127.0.0.0/8"), LocalIpv4Addresses()), "127.0.0.1");
}

}  // namespace
}  // namespace meshsense
