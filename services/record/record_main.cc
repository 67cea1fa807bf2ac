// meshsense-record: every topic of a DDS domain (or --topics) to an MCAP file.
#include "services/record/record_node.h"

int main(int argc, char** argv) {
  static meshsense::record::RecordFlags flags;
  return meshsense::ServiceMain(
      argc, argv,
      {"record", "record DDS topics to an MCAP file (raw CDR, IDL schemas)",
       [](CLI::App& app) { meshsense::record::AddRecordFlags(app, flags); }, true},
      [](meshsense::Service& s) {
        return std::make_unique<meshsense::record::RecordNode>(s, flags);
      });
}
