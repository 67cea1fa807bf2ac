#!/usr/bin/env python3
"""deploy/containers/compose.yaml brought up with podman-compose (issue 14, docs/containers.md):
one container per node (sim, ground station, its recorder, aircraft 1..3) on an internal network
without DNS, the mission at 4x, and the faults a field team meets:

  - a service killed inside an aircraft's container (meshsense-node restarts it),
  - an aircraft's container crashing (its meshsense-node SIGKILLed; the engine restarts it),
  - an aircraft's container stopped and started again,
  - an aircraft's container disconnected from the mesh network for 15 s and reconnected.

Checked from the recorder's MCAP file (decoded by Foxglove's own readers, tests/interop) and the
containers' logs: every service of every node reported, both emitters estimated, and each faulted
aircraft heard again after its fault; nothing left behind (containers, volumes, network,
net.ipv4.ip_forward). Skipped (exit 77), saying why, where podman or podman-compose cannot run.

usage: compose_test.py BIN_DIR SOURCE_DIR BUILD_DIR"""
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time

import yaml  # python3-yaml, which podman-compose depends on

from soak_checks import Checks

bin_dir, src, build = (os.path.abspath(a) for a in sys.argv[1:4])
conf = f"{src}/deploy/containers/containers.conf"
env = dict(os.environ, CONTAINERS_CONF=conf, MESHSENSE_IMAGE="localhost/meshsense:compose-test",
           MESHSENSE_NETWORK="meshsense_compose_test", MESHSENSE_SPEED="4")
project = "mscompose"
podman = ["podman"]
compose = ["podman-compose", "-p", project, "-f", f"{src}/deploy/containers/compose.yaml"]


def run(cmd, timeout=120, check=False):
    p = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    if check and p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}: {p.stderr.strip()[-800:]}")
    return p


def container(service):
    return f"{project}_{service}_1"


for tool in ("podman", "runc", "podman-compose", "node"):
    if not shutil.which(tool):
        print(f"SKIP: {tool} is not installed (./deploy/test installs it)")
        sys.exit(77)
if os.geteuid() != 0:
    print("SKIP: podman's bridge networks need root here")
    sys.exit(77)
probe = run(podman + ["info", "--format", "{{.Host.OCIRuntime.Name}}"])
if probe.returncode != 0:
    print(f"SKIP: podman cannot run here: {probe.stderr.strip()[-500:]}")
    sys.exit(77)
if not os.path.isdir(f"{src}/tests/interop/node_modules/@mcap/core"):
    print("SKIP: the MCAP readers (npm, tests/interop) are not installed (./deploy/test installs them)")
    sys.exit(77)

check = Checks()
forward = open("/proc/sys/net/ipv4/ip_forward").read().strip()
out = tempfile.mkdtemp(prefix="meshsense-compose-")
faults = {}


def down():
    run(compose + ["down", "-v", "-t", "10"], timeout=180)
    run(podman + ["network", "rm", "-f", env["MESHSENSE_NETWORK"]])
    with open("/proc/sys/net/ipv4/ip_forward", "w") as f:
        f.write(forward)


try:
    mk = run([f"{src}/deploy/containers/make-image", build, env["MESHSENSE_IMAGE"]], timeout=600, check=True)
    print(mk.stdout.strip())
    down()  # whatever an interrupted run left
    run(podman + ["network", "create", "--internal", "--disable-dns", "--subnet", "198.18.100.0/24",
                  "--ip-range", "198.18.100.0/29", env["MESHSENSE_NETWORK"]], check=True)
    with open("/proc/sys/net/ipv4/ip_forward", "w") as f:
        f.write(forward)  # creating a bridge network turns forwarding on: put it back
    t_up = time.time()
    up = run(compose + ["up", "-d"], timeout=300)
    check(up.returncode == 0, f"podman-compose up -d exited {up.returncode}")
    services = ["sim", "ground", "recorder", "aircraft-1", "aircraft-2", "aircraft-3"]
    addresses = {s: run(podman + ["inspect", container(s), "--format",
                                  "{{range .NetworkSettings.Networks}}{{.IPAddress}}{{end}}"]).stdout.strip()
                 for s in services}
    print("addresses:", addresses)
    check(sorted(addresses.values()) == [f"198.18.100.{i}" for i in range(2, 8)],
          "the six nodes hold the network's six addresses (198.18.100.2-7), the peers they all name")

    def logs(s):
        p = run(podman + ["logs", container(s)])
        return p.stdout + p.stderr

    # The flight is under way once all three aircraft fly their planners' plans (sim: offboard).
    deadline = time.time() + 120
    while time.time() < deadline and logs("sim").count("offboard requested") < 3:
        time.sleep(1)  # polling the containers' logs, bounded
    t_flying = time.time()
    check(logs("sim").count("offboard requested") >= 3,
          f"all three aircraft fly their plans {t_flying - t_up:.1f} s after up")

    def wait(seconds):
        time.sleep(seconds)  # the mission runs on its own in the meantime: the faults are spaced

    wait(10)
    # 1. A service killed inside aircraft 1 (SIGKILL to its planner; the shell's kill builtin).
    faults["planner_killed"] = time.time()
    k = run(podman + ["exec", container("aircraft-1"), "sh", "-c",
                      "for p in /proc/[0-9]*; do read c < $p/comm 2>/dev/null || continue; "
                      "[ \"$c\" = meshsense-plann ] && kill -9 ${p#/proc/} && echo ${p#/proc/}; done"])
    check(k.stdout.strip() != "", f"aircraft 1's planner killed (pid {k.stdout.strip()} in its container)")
    wait(10)
    # 2. Aircraft 3's container crashes: its meshsense-node (PID 1) SIGKILLed from outside.
    pid = run(podman + ["inspect", "-f", "{{.State.Pid}}", container("aircraft-3")]).stdout.strip()
    faults["aircraft_3_crashed"] = time.time()
    os.kill(int(pid), 9)
    wait(15)
    restarts = run(podman + ["inspect", "-f", "{{.RestartCount}} {{.State.Status}}", container("aircraft-3")]).stdout.split()
    check(restarts and int(restarts[0]) >= 1 and restarts[1] == "running",
          f"aircraft 3's container restarted by the engine (restart count, state: {restarts})")
    # 3. Aircraft 2's container stopped for 15 s, then started again.
    faults["aircraft_2_stopped"] = time.time()
    run(podman + ["stop", "-t", "10", container("aircraft-2")], check=True)
    wait(15)
    faults["aircraft_2_starting"] = time.time()  # (it may be up before `start` returns)
    run(podman + ["start", container("aircraft-2")], check=True)
    faults["aircraft_2_started"] = time.time()
    wait(10)
    # 4. Aircraft 1 off the mesh for 15 s, then back (the engine gives it the one free address).
    run(podman + ["network", "disconnect", env["MESHSENSE_NETWORK"], container("aircraft-1")], check=True)
    faults["aircraft_1_disconnected"] = time.time()
    wait(15)
    faults["aircraft_1_reconnecting"] = time.time()
    run(podman + ["network", "connect", env["MESHSENSE_NETWORK"], container("aircraft-1")], check=True)
    faults["aircraft_1_reconnected"] = time.time()
    wait(30)
    # Stop (SIGTERM, 10 s: meshsense-node gives its services 5 s) so that the recording is closed.
    t_stop = time.time()
    st = run(compose + ["stop", "-t", "10"], timeout=180)
    check(st.returncode == 0, f"podman-compose stop exited {st.returncode}")
    for s in services:
        with open(f"{out}/{s}.log", "w") as f:
            f.write(logs(s))
    a1 = open(f"{out}/aircraft-1.log").read()
    check("meshsense-planner exited with status 137" in a1 and a1.count("meshsense-planner 0.1.0 started") >= 2,
          "meshsense-node restarted aircraft 1's killed planner")
    rec = open(f"{out}/recorder.log").read()
    check("recorded " in rec, "the recorder closed its file: " +
          next((l.split("] ", 3)[-1] for l in rec.splitlines() if "recorded " in l), "no summary"))
    mount = run(podman + ["volume", "inspect", f"{project}_recordings", "--format", "{{.Mountpoint}}"]).stdout.strip()
    shutil.copy(f"{mount}/mission.mcap", f"{out}/mission.mcap")
    dec = subprocess.run(["node", f"{src}/tests/interop/mcap_interop.mjs", "decode", f"{out}/mission.mcap",
                          f"{out}/mission.json"], capture_output=True, text=True, timeout=300)
    check(dec.returncode == 0, f"the recording decodes with Foxglove's readers ({dec.stderr.strip()[-300:]})")
    msgs = json.load(open(f"{out}/mission.json"))["messages"] if dec.returncode == 0 else []

    reported = {(int(m["fields"]["node_id"]), m["fields"]["service"]) for m in msgs if m["topic"] == "ServiceHealth"}
    expected = {(0, "fusion"), (0, "linkmon"), (0, "record"), (999, "sim")} | {
        (n, s) for n in (1, 2, 3) for s in ("gateway", "ingest", "planner", "linkmon")}
    check(expected <= reported, f"every service of every node reported its health (missing: {sorted(expected - reported)})")
    for n in (1, 2, 3):
        meas = [m for m in msgs if m["topic"] == "RssiMeasurement" and int(m["fields"]["vehicle_id"]) == n]
        plans = [m for m in msgs if m["topic"] == "Plan" and int(m["fields"]["vehicle_id"]) == n]
        check(len(meas) > 0 and len(plans) > 0, f"aircraft {n}: {len(meas)} measurements, {len(plans)} plans recorded")
    pids = {m["fields"]["pid"] for m in msgs if m["topic"] == "ServiceHealth"
            and int(m["fields"]["node_id"]) == 1 and m["fields"]["service"] == "planner"}
    check(len(pids) >= 2, f"aircraft 1's planner reported from {len(pids)} processes (killed and restarted)")
    # The faults were real: nothing of aircraft 2 while stopped, nor of aircraft 1 while off the
    # mesh (1 s after each began: what was in flight may still land).
    for what, node, t0, t1 in (("aircraft 2 while stopped", 2, faults["aircraft_2_stopped"] + 1, faults["aircraft_2_starting"]),
                               ("aircraft 1 while disconnected", 1, faults["aircraft_1_disconnected"] + 1,
                                faults["aircraft_1_reconnecting"])):
        during = [m for m in msgs if m["topic"] == "Plan" and int(m["fields"]["vehicle_id"]) == node
                  and t0 < int(m["log_time"]) / 1e9 < t1]
        at = sorted(int(m["log_time"]) / 1e9 - t0 for m in during)
        check(not during, f"{what}: {len(during)} plans recorded in those {t1 - t0:.0f} s" +
              (f" (at {at[0]:.2f} to {at[-1]:.2f} s)" if at else ""))
    # Each faulted aircraft heard again afterwards, and how soon (from the recorder's receive time).
    for what, node, t in (("aircraft 3 after its crash", 3, faults["aircraft_3_crashed"]),
                          ("aircraft 2 after its restart", 2, faults["aircraft_2_started"]),
                          ("aircraft 1 after its reconnection", 1, faults["aircraft_1_reconnected"])):
        later = [m for m in msgs if m["topic"] == "Plan" and int(m["fields"]["vehicle_id"]) == node
                 and int(m["log_time"]) / 1e9 > t]
        first = min((int(m["log_time"]) / 1e9 for m in later), default=None)
        check(first is not None, f"{what}: plans again " +
              (f"{first - t:.1f} s later ({len(later)} plans)" if first else "never"))
    # Both emitters estimated: the last estimate of each against the scenario's truth.
    sc = yaml.safe_load(open(f"{src}/deploy/scenarios/default.yaml"))
    truth = {int(e["id"]): (float(e["x_m"]), float(e["y_m"])) for e in sc["emitters"]}
    for e in (1, 2):
        est = [m for m in msgs if m["topic"] == "TargetEstimate" and int(m["fields"]["emitter_id"]) == e]
        if not est:
            check(False, f"emitter {e}: no estimate recorded")
            continue
        mean = est[-1]["fields"]["mean"]
        err = math.hypot(float(mean[0]) - truth[e][0], float(mean[1]) - truth[e][1])
        check(True, f"emitter {e}: {len(est)} estimates, the last {err:.1f} m from the truth")
    summary = {"faults_s_after_flying": {k: round(v - t_flying, 1) for k, v in faults.items()},
               "wall_s": round(t_stop - t_up, 1), "messages": len(msgs)}
    print(json.dumps(summary))
finally:
    down()
    left = run(podman + ["ps", "-a", "--filter", f"label=io.podman.compose.project={project}", "--format",
                         "{{.Names}}"]).stdout.split()
    vols = [v for v in run(podman + ["volume", "ls", "--format", "{{.Name}}"]).stdout.split() if v.startswith(project + "_")]
    nets = run(podman + ["network", "exists", env["MESHSENSE_NETWORK"]]).returncode == 0
    check(not left and not vols and not nets, f"nothing left behind (containers {left}, volumes {vols}, network {nets})")
    check(open("/proc/sys/net/ipv4/ip_forward").read().strip() == forward, f"net.ipv4.ip_forward is {forward} again")
sys.exit(check.finish(out))
