#include "services/ingest/ingest_node.h"

int main(int argc, char** argv) {
  return meshsense::ServiceMain(
      argc, argv,
      {"ingest",
       "RF receiver serial line -> journal -> RssiMeasurement; answers BackfillRequest",
       {},
       true},
      [](meshsense::Service& s) { return meshsense::ingest::MakeIngestNode(s); });
}
