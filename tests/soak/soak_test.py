#!/usr/bin/python3
"""Soak with faults (issue 8): meshsense-mission soak over the emulated mesh, then every requirement
checked on soak.json and on the machine. Usage: soak_test.py BIN_DIR SOURCE_DIR DURATION_S"""
import json
import os
import subprocess
import sys
import tempfile

bin_dir, src, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
if os.geteuid() != 0 or subprocess.run(["ip", "netns", "list"], capture_output=True).returncode:
    print("SKIP: the soak needs root and ip netns (network namespaces)")
    sys.exit(77)
out = tempfile.mkdtemp(prefix="meshsense-soak-") + "/soak"
cmd = [f"{bin_dir}/meshsense-mission", "soak", f"{src}/deploy/scenarios/default.yaml", "--out", out,
       "--duration", str(int(duration)), "--faults", "kill,partition,discovery", "--seed", "1"]
print(" ".join(cmd), flush=True)
p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
err = p.communicate(timeout=duration * 2 + 600)[1]
print(err[-4000:])
failures = []
def check(ok, what):
    print(("PASS: " if ok else "FAIL: ") + what)
    if not ok:
        failures.append(what)
check(p.returncode == 0, f"meshsense-mission soak exited {p.returncode}")
s = json.load(open(f"{out}/soak.json"))
m = s["measurements"]
check(s["duration_s"] >= duration, f"duration {s['duration_s']} >= {duration}")
want_faults = 5 if duration >= 300 else 1
check(s["faults_injected"] >= want_faults, f"faults injected {s['faults_injected']} >= {want_faults}")
check(s["restarts"] >= 1, f"restarts {s['restarts']} >= 1")
check(m["produced"] > 0, f"measurements produced {m['produced']} > 0")
check(m["lost"] == 0, f"measurements lost {m['lost']} == 0")
# Honest accounting: every measurement produced is fused or rejected with a reason (a pose-less one
# while a gateway was down), once; lost is what is left and is never clamped.
check(m["fused"] + m["rejected"] + m["lost"] == m["produced"],
      f"fused {m['fused']} + rejected {m['rejected']} ({m['rejected_by_reason']}) + lost {m['lost']} == produced {m['produced']}")
check(m["held"] == m["fused"] + m["rejected"], f"held {m['held']} == fused + rejected (each exactly once)")
for v in s["vehicles"]:
    check(v["lost"] == 0 and v["missing"] == 0, f"aircraft {v['id']}: lost {v['lost']}, missing {v['missing']} == 0")
check(s["failsafe_engagements"] >= 1, f"gateway loiter engaged {s['failsafe_engagements']} >= 1 times")
check(s["max_estimate_gap_s"] <= 10, f"max estimate gap outside partitions {s['max_estimate_gap_s']:.1f} s <= 10 s")
grown = {k: v for k, v in s.get("memory", {}).items() if v["growth"] > 0.10}
check(s.get("memory_within_10pct", False), f"resident memory within 10% of its value after warm-up (over: {grown})")
slopes = {k: round(v["slope_mb_per_h"], 3) for k, v in s.get("memory", {}).items() if v["slope_span_h"] >= 0.5}
print(f"memory slope after warm-up [MB/h] per process (instances that ran >= 0.5 h): {slopes}")
if duration >= 3600:
    # Bounded for hours (docs/operations.md): no process grows by 1 MB an hour, and the batch
    # smoother's cost does not grow with the mission (docs/estimation.md, summarised past).
    check(s["memory_slope_mb_per_h_max"] is not None and s["memory_slope_mb_per_h_max"] < 1.0,
          f"largest resident-memory slope {s['memory_slope_mb_per_h_max']} MB/h < 1 MB/h ({slopes})")
    for node, f in s["fusion_solve"].items():
        check(f["last_quarter_median_ms"] <= 1.5 * f["first_quarter_median_ms"] + 1.0,
              f"fusion {node} batch solve time flat: median {f['first_quarter_median_ms']:.2f} ms "
              f"in the first quarter, {f['last_quarter_median_ms']:.2f} ms in the last")
    check(len(s["fusion_solve"]) > 0, "fusion reported its batch solve times")
# No leaked processes or namespaces.
left = subprocess.run(["pgrep", "-f", out], capture_output=True, text=True).stdout.split()
check(not left, f"no process of the soak left running ({left})")
ns = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
check(f"ms{p.pid}-" not in ns, "the soak's network namespaces are removed")
print(json.dumps({k: s[k] for k in ("duration_s", "faults_injected", "restarts", "measurements",
                                     "max_estimate_gap_s", "failsafe_engagements", "rejected_inputs",
                                     "memory_slope_mb_per_h_max", "fusion_solve")}))
sys.exit(1 if failures else 0)
