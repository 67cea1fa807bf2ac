#include "common/mesh/batman.h"

#include <gtest/gtest.h>

namespace meshsense::mesh {
namespace {

TEST(Batman, ParsesOriginatorTable) {
  const std::string table =
      "   02:ba:de:af:fe:02    0.532s   (200) 02:ba:de:af:fe:03 [      bat0]\n"
      " * 02:ba:de:af:fe:02    0.532s   (180) 02:ba:de:af:fe:02 [      bat0]\n"
      " * 02:ba:de:af:fe:03    1.020s   (255) 02:ba:de:af:fe:03 [      bat0]\n"
      "garbage line\n"
      " * 02:ba:de:af:fe:04    0.100s   (999) 02:ba:de:af:fe:04 [      bat0]\n";
  int bad = 0;
  auto o = ParseBatmanOriginators(table, &bad);
  EXPECT_EQ(bad, 2);
  ASSERT_EQ(o.size(), 2u);
  EXPECT_EQ(o["02:ba:de:af:fe:02"].tq, 180);  // the selected route, not the higher alternative
  EXPECT_EQ(o["02:ba:de:af:fe:02"].next_hop, "02:ba:de:af:fe:02");
  EXPECT_EQ(o["02:ba:de:af:fe:03"].tq, 255);
  EXPECT_NEAR(o["02:ba:de:af:fe:03"].last_seen_s, 1.02, 1e-12);
}

}  // namespace
}  // namespace meshsense::mesh
