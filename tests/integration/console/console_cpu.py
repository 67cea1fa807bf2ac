#!/usr/bin/python3
"""Measures meshsense-console's CPU during a mission (issue 13's target: < 5% of one core with four
aircraft at 10x): runs `meshsense-mission run SCENARIO --speed 10 --mesh netns --console`, keeps one
event-stream client connected (as a page would be), and reads the console's CPU time from /proc over
WINDOW_S seconds of flight. Prints one JSON line.
Usage: console_cpu.py BIN_DIR SOURCE_DIR [SCENARIO.yaml] [WINDOW_S]"""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
import urllib.request

bin_dir, src = sys.argv[1], sys.argv[2]
scenario = sys.argv[3] if len(sys.argv) > 3 else f"{src}/deploy/scenarios/four-uav-chain.yaml"
window = float(sys.argv[4]) if len(sys.argv) > 4 else 40.0
with socket.socket() as s:
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
out = tempfile.mkdtemp(prefix="meshsense-console-cpu-")
mission = subprocess.Popen([f"{bin_dir}/meshsense-mission", "run", scenario, "--out", out, "--speed", "10",
                            "--mesh", "netns", "--seed", "1", "--console", f"127.0.0.1:{port}"],
                           stderr=subprocess.PIPE, text=True)
up = threading.Event()
def read():
    for line in mission.stderr:
        if "console on" in line:
            up.set()
threading.Thread(target=read, daemon=True).start()
try:
    if not up.wait(60):
        sys.exit("the console did not come up")
    frames = {"n": 0, "bytes": 0}
    def client():
        with urllib.request.urlopen(f"http://127.0.0.1:{port}/events", timeout=10) as r:
            for line in r:
                if line.startswith(b"data: "):
                    frames["n"] += 1
                    frames["bytes"] += len(line)
    threading.Thread(target=client, daemon=True).start()
    def console_pid():
        for d in os.listdir("/proc"):
            try:
                argv = open(f"/proc/{d}/cmdline", "rb").read().split(b"\0")
            except OSError:
                continue
            if argv and os.path.basename(argv[0]) == b"meshsense-console" and out.encode() in b" ".join(argv):
                return int(d)
    pid = console_pid()
    def cpu():
        f = open(f"/proc/{pid}/stat").read().rsplit(")", 1)[1].split()
        return (int(f[11]) + int(f[12])) / os.sysconf("SC_CLK_TCK")
    time.sleep(5)  # past start-up
    c0, t0, n0 = cpu(), time.monotonic(), frames["n"]
    time.sleep(window)
    c1, t1, n1 = cpu(), time.monotonic(), frames["n"]
    rss = int(open(f"/proc/{pid}/statm").read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    print(json.dumps({"scenario": os.path.basename(scenario), "speed": 10, "window_s": round(t1 - t0, 1),
                      "console_cpu_percent_of_one_core": round(100 * (c1 - c0) / (t1 - t0), 2),
                      "frames_per_s": round((n1 - n0) / (t1 - t0), 2),
                      "mean_frame_bytes": frames["bytes"] // max(frames["n"], 1),
                      "console_rss_mb": round(rss / 2**20, 1)}))
finally:
    mission.send_signal(signal.SIGINT)
    try:
        mission.wait(60)
    except subprocess.TimeoutExpired:
        mission.kill()
