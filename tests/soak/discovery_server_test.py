#!/usr/bin/env python3
"""Losing the primary Discovery Server (issue 14, docs/deployment.md "Discovery Server"):
meshsense-mission soak over the emulated mesh with every participant a client of the primary
(ground station) and the backup (aircraft 1) servers, the primary killed and held down for 30 s of
sim time at each fault. Nothing may be lost and the estimates must keep flowing through the backup
(gap <= 10 s); how fast the restarted primary relearns the participants is printed, not bounded
(Fast DDS 2.9 clients that had nothing new to announce reconnect late: docs/deployment.md).

usage: discovery_server_test.py BIN_DIR SOURCE_DIR [DURATION_S]"""
import json
import os
import subprocess
import sys
import tempfile

from soak_checks import Checks

bin_dir, src = sys.argv[1], sys.argv[2]
duration = int(sys.argv[3]) if len(sys.argv) > 3 else 150
if os.geteuid() != 0 or subprocess.run(["ip", "netns", "list"], capture_output=True).returncode != 0:
    print("SKIP: needs root and ip netns (network namespaces)")
    sys.exit(77)
out = tempfile.mkdtemp(prefix="meshsense-ds-") + "/soak"
cmd = [f"{bin_dir}/meshsense-mission", "soak", f"{src}/deploy/scenarios/default.yaml", "--out", out,
       "--duration", str(duration), "--faults", "discovery", "--seed", "1", "--speed", "2",
       "--discovery", "server"]
print(" ".join(cmd), flush=True)
p = subprocess.run(cmd, stderr=subprocess.PIPE, text=True, timeout=duration * 2 + 600)
print(p.stderr[-3000:])
check = Checks()
check(p.returncode == 0, f"meshsense-mission soak exited {p.returncode}")
s = json.load(open(f"{out}/soak.json"))
r = json.load(open(f"{out}/report.json"))
m = s["measurements"]
check(r["startup"].get("discovery") == "server", f"discovered through the servers ({r['startup']})")
check(r["startup"].get("team_discovered") is True, "every planner matched every plan before the flight")
kills = [f for f in s["faults"] if f["fault"] == "discovery"]
check(len(kills) >= 1, f"the primary Discovery Server was killed {len(kills)} times")
check(m["produced"] > 0 and m["lost"] == 0, f"produced {m['produced']}, lost {m['lost']} == 0")
check(m["fused"] + m["rejected"] == m["produced"], f"fused {m['fused']} + rejected {m['rejected']} == produced")
check(s["max_estimate_gap_s"] <= 10, f"max estimate gap {s['max_estimate_gap_s']:.1f} s <= 10 s (through the backup)")
counters = r.get("counters", {})
known = counters.get("0-discovery", {}).get("server_participants", 0)
check(known > 0, f"the restarted primary knows {known} participants at the end")
for f in kills:
    print(f"primary down at t={f['t']:.0f} s for {f['held_down_s']:.0f} s (sim); knew "
          f"{f.get('participants_known_before')} before; reconnected to every live participant "
          f"{f.get('reconnect_s', 'not within the mission')} s after its restart")
print(json.dumps({"faults": s["faults"], "measurements": m, "max_estimate_gap_s": s["max_estimate_gap_s"],
                  "primary_knows_at_end": known, "backup_knows_at_end":
                  next((c.get("server_participants") for k, c in counters.items() if k.endswith("-discovery")
                        and not k.startswith("0-")), None)}))
sys.exit(check.finish(os.path.dirname(out)))
