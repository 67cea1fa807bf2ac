#!/usr/bin/env bash
# A participant with the default profile opens no socket bound to, and sends nothing to, a
# non-loopback address. The participants run in a namespace of our own with a veth interface
# (198.18.7.1) to a second namespace; nftables counts every packet leaving through the veth and
# every packet arriving at the peer, ss lists every socket the participants hold.
# The participants: meshsense-ping (our layer and plain Fast DDS), or the command given as arguments
# (the Cyclone DDS exchange of tests/interop/cyclone). MESHSENSE_LOOPBACK_ANY_BIND=1 accepts receive
# sockets bound to 0.0.0.0 (Cyclone DDS 0.10 has no option to bind them to its interface); the
# packet counters still must stay at 0.
set -euo pipefail
BIN=${MESHSENSE_BIN_DIR:?}
NS=msloop$$
A=${NS}a B=${NS}b
ERR=$(mktemp "${TMPDIR:-/tmp}/$NS.err.XXXXXX")  # the participants' stderr: kept if this fails
cleanup() {
  local rc=$?
  ip netns del "$A" 2>/dev/null || true
  ip netns del "$B" 2>/dev/null || true
  if [ $rc -eq 0 ] && [ "${MESHSENSE_KEEP_TEST_DIRS:-0}" != 1 ]; then rm -f "$ERR"; else echo "kept $ERR"; fi
}
trap cleanup EXIT
ip netns add "$A"
ip netns add "$B"
ip link add "v${NS}" type veth peer name "w${NS}"
ip link set "v${NS}" netns "$A"
ip link set "w${NS}" netns "$B"
for ns in "$A" "$B"; do ip netns exec "$ns" sysctl -qw net.ipv6.conf.all.disable_ipv6=1; done
ip -n "$A" addr add 198.18.7.1/24 dev "v${NS}"
ip -n "$B" addr add 198.18.7.2/24 dev "w${NS}"
ip -n "$A" link set lo up
ip -n "$A" link set "v${NS}" up
ip -n "$B" link set "w${NS}" up
ip netns exec "$A" nft -f - <<NFT
table inet probe {
  chain out { type filter hook output priority 0; oifname != "lo" counter; }
}
NFT
ip netns exec "$B" nft -f - <<NFT
table inet probe {
  chain in { type filter hook input priority 0; counter; }
}
NFT
# Discovery, matching and 400 round trips through our layer and plain Fast DDS, both styles.
if [ $# -gt 0 ]; then
  ip netns exec "$A" "$@" >/dev/null 2>"$ERR" &
else
  ip netns exec "$A" "$BIN/meshsense-ping" --samples 400 --rounds 1 >/dev/null 2>"$ERR" &
fi
PING=$!
any=${MESHSENSE_LOOPBACK_ANY_BIND:-0}
# While it runs, every UDP socket in the namespace must be bound to loopback.
bad=""
for _ in $(seq 1 40); do
  kill -0 $PING 2>/dev/null || break
  s=$(ip netns exec "$A" ss -uanH | awk '{print $4}' | grep -v -E '^127\.' || true)
  [ "$any" = 1 ] && s=$(echo "$s" | grep -v -E '^0\.0\.0\.0:' || true)
  [ -n "$s" ] && bad="$bad $s"
  sleep 0.1
done
wait $PING || { echo "FAIL: the participants failed: $(tail -n 3 "$ERR")"; exit 1; }
out=$(ip netns exec "$A" nft list chain inet probe out | grep -oE 'packets [0-9]+' | awk '{print $2}')
in=$(ip netns exec "$B" nft list chain inet probe in | grep -oE 'packets [0-9]+' | awk '{print $2}')
echo "packets out of the veth: $out, arriving at the peer: $in, non-loopback sockets: ${bad:-none}"
[ -z "$bad" ] || { echo "FAIL: sockets bound off loopback:$bad"; exit 1; }
[ "$out" = 0 ] || { echo "FAIL: $out packets left through a non-loopback interface"; exit 1; }
[ "$in" = 0 ] || { echo "FAIL: $in packets reached the peer namespace"; exit 1; }
echo "PASS"
