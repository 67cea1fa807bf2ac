#!/usr/bin/env bash
# Both directions of the Cyclone DDS exchange of dds_interop_test, for loopback_only_test.sh to watch:
# our probe writes and Cyclone reads, then Cyclone writes and our probe reads. Exit 0 when both saw
# all 13 types intact.
set -euo pipefail
BIN=${MESHSENSE_BIN_DIR:?}
CONFIG=$(dirname "$0")/loopback.xml
"$BIN/meshsense-topic-probe" --publish --suffix _lo$$ --timeout 30 &
PUB=$!
"$BIN/meshsense-cyclone-peer" --read --config "$CONFIG" --suffix _lo$$ --timeout 25 >&2
kill $PUB
"$BIN/meshsense-cyclone-peer" --write --config "$CONFIG" --suffix _li$$ --node 2 --timeout 30 >/dev/null &
SUB=$!
"$BIN/meshsense-topic-probe" --receive --suffix _li$$ --timeout 25 >&2
kill $SUB
wait 2>/dev/null || true
