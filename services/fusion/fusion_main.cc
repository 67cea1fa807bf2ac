#include "services/fusion/fusion_node.h"

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv,
      {"fusion",
       "RssiMeasurement + backfill -> journal -> UKF and batch smoother -> TargetEstimate",
       {},
       true},
      [](meshsense::Service& s) { return meshsense::fusion::MakeFusionNode(s); });
}
