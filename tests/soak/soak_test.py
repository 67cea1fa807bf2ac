#!/usr/bin/python3
"""Soak with faults (issue 8): meshsense-mission soak over the emulated mesh, then every requirement
checked on soak.json and on the machine.
Usage: soak_test.py BIN_DIR SOURCE_DIR DURATION_S [--containers BUILD_DIR] [--speed X]
--containers: every process in a podman container of its own (docs/containers.md), from an image
made of BUILD_DIR by deploy/containers/make-image; faults are container kills and network
disconnects; skipped (exit 77) with the reason when podman cannot run containers here."""
import json
import os
import shutil
import subprocess
import sys
import tempfile

from soak_checks import Checks

bin_dir, src, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
opts = dict(zip(sys.argv[4::2], sys.argv[5::2]))
containers = "--containers" in opts
speed = opts.get("--speed", "1")
if os.geteuid() != 0 or subprocess.run(["ip", "netns", "list"], capture_output=True).returncode:
    print("SKIP: the soak needs root and ip netns (network namespaces)")
    sys.exit(77)
image = "localhost/meshsense:soak-test"
podman = ["podman", "--runtime", "runc", "--events-backend", "file"]
if containers:
    if not shutil.which("podman") or not shutil.which("runc"):
        print("SKIP: podman or runc is not installed (./deploy/test installs both)")
        sys.exit(77)
    probe = subprocess.run(podman + ["info", "--format", "{{.Host.OCIRuntime.Name}}"],
                           capture_output=True, text=True)
    if probe.returncode != 0:
        print(f"SKIP: podman cannot run here: {probe.stderr.strip()[-500:]}")
        sys.exit(77)
    mk = subprocess.run([f"{src}/deploy/containers/make-image", opts["--containers"], image],
                        capture_output=True, text=True)
    print(mk.stdout + mk.stderr, flush=True)
    if mk.returncode != 0:
        print("FAIL: the image could not be built")
        sys.exit(1)
out = tempfile.mkdtemp(prefix="meshsense-soak-") + "/soak"
faults = "kill,disconnect" if containers else "kill,partition,discovery"
cmd = [f"{bin_dir}/meshsense-mission", "soak", f"{src}/deploy/scenarios/default.yaml", "--out", out,
       "--duration", str(int(duration)), "--faults", faults, "--seed", "1", "--speed", speed]
if containers:
    cmd += ["--containers", image]
print(" ".join(cmd), flush=True)
p = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
err = p.communicate(timeout=duration * 2 + 600)[1]
print(err[-4000:])
check = Checks()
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
# Every fault recovered: a killed service's next instance reported health, a cut-off aircraft's
# measurements reached fusion again after its links came back (soak.json faults[].recovered_s).
check(s["faults_unrecovered"] == 0, f"faults recovered {s['faults_recovered']}, unrecovered {s['faults_unrecovered']} "
      f"(slowest {s['recovery_s_max']:.1f} s)")
# What the ground station heard (docs/mission.md "Soak"): reported, not bounded, for the aircraft's
# services (over a lossy mesh a restarted one may stay unheard for the rest of the flight). Bounded
# where it is certain: nothing is heard before it is back, and a killed ground service (on the
# ground watch's own node) is heard again.
kills = [f for f in s["faults"] if f["fault"] == "kill"]
check(s.get("kills_heard_at_ground", 0) + s.get("kills_unheard_at_ground", 0) == len(kills),
      f"the ground watch followed every kill ({s.get('kills_heard_at_ground')} heard, "
      f"{s.get('kills_unheard_at_ground')} not, of {len(kills)})")
for f in kills:
    if "heard_at_ground_s" in f:
        check(f["heard_at_ground_s"] >= f.get("held_down_s", 0),
              f"{f['process']} heard at the ground {f['heard_at_ground_s']:.1f} s after its kill, "
              f"not before its restart ({f.get('held_down_s', 0)} s)")
    if f["process"].startswith("ground-"):
        check("heard_at_ground_s" in f, f"{f['process']} (on the ground) heard at the ground again")
print("kills heard at the ground [s from the kill]: " +
      ", ".join(f"{f['process']} {f.get('heard_at_ground_s', 'never')}" for f in kills))
kinds = [f["fault"] for f in s["faults"]]
# This soak discovers through the Discovery Servers (the mission's default), so `discovery` kills
# the primary among the other faults; tests/soak/discovery_server_test.py does only that.
if containers:
    check("kill" in kinds and "disconnect" in kinds, f"container kills and network disconnects injected ({kinds})")
    check(all(f.get("container") for f in s["faults"] if f["fault"] == "kill"), "every kill was a container kill")
    c = s.get("containers", {})
    check(c.get("started", 0) >= 15 and c.get("left_after_stop", 1) == 0,
          f"containers: {c.get('started')} started, {c.get('left_after_stop')} left after the stop")
    left = subprocess.run(podman + ["ps", "-a", "--filter", "label=meshsense.run", "--format", "{{.Names}}"],
                          capture_output=True, text=True).stdout.split()
    check(not left, f"no container left behind ({left})")
# No leaked processes or namespaces.
left = subprocess.run(["pgrep", "-f", out], capture_output=True, text=True).stdout.split()
check(not left, f"no process of the soak left running ({left})")
ns = subprocess.run(["ip", "netns", "list"], capture_output=True, text=True).stdout
check(f"ms{p.pid}-" not in ns, "the soak's network namespaces are removed")
print(json.dumps({k: s.get(k) for k in ("duration_s", "faults_injected", "faults_recovered",
                                     "recovery_s_max", "containers", "restarts", "measurements",
                                     "max_estimate_gap_s", "failsafe_engagements", "rejected_inputs",
                                     "memory_slope_mb_per_h_max", "fusion_solve")}))
sys.exit(check.finish(os.path.dirname(out)))
