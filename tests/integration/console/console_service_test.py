#!/usr/bin/python3
"""meshsense-console as a process (issue 13): a malformed listen address is a config error (exit 2,
one line); a good one serves the page, its assets with a same-origin-only security policy, a
snapshot and the event stream, answers 404 otherwise, and SIGTERM stops it cleanly.
Usage: console_service_test.py BIN_DIR"""
import json
import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.error
import urllib.request

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "support"))
import work_dir  # noqa: E402  (tests/support/work_dir.py)

console = f"{sys.argv[1]}/meshsense-console"
work = tempfile.mkdtemp(prefix="meshsense-console-service-")
failures = []
def check(ok, what):
    print(("PASS: " if ok else "FAIL: ") + what, flush=True)
    if not ok:
        failures.append(what)

def config(listen):
    path = f"{work}/c-{len(os.listdir(work))}.yaml"
    with open(path, "w") as f:
        f.write(f"console:\n  listen: '{listen}'\n")
    return path

for bad in ["127.0.0.1:99999", "127.0.0.1", "nowhere:80", ":8080", "127.0.0.1:http"]:
    r = subprocess.run([console, "--config", config(bad)], capture_output=True, text=True, timeout=30)
    lines = r.stderr.strip().splitlines()
    check(r.returncode == 2 and len(lines) == 1 and "console.listen" in lines[0],
          f"listen '{bad}': exit {r.returncode}, {len(lines)} line(s): {lines[:2]}")

with socket.socket() as s:
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
base = f"http://127.0.0.1:{port}"
p = subprocess.Popen([console, "--config", config(f"127.0.0.1:{port}")], stderr=subprocess.PIPE, text=True)
try:
    def get(path):
        with urllib.request.urlopen(base + path, timeout=5) as r:
            return r.status, dict(r.headers), r.read()
    end, page = time.monotonic() + 20, None
    while time.monotonic() < end and page is None:
        try:
            page = get("/")
        except (urllib.error.URLError, ConnectionError):
            time.sleep(0.1)
    check(page is not None and page[0] == 200 and b"<svg id=\"map\"" in page[2], "GET / serves the page")
    if page:
        csp = page[1].get("Content-Security-Policy", "")
        check("default-src 'none'" in csp and "connect-src 'self'" in csp, f"same-origin policy: {csp}")
    for path, kind in [("/console.js", "text/javascript"), ("/console.css", "text/css")]:
        st, h, body = get(path)
        check(st == 200 and h.get("Content-Type", "").startswith(kind) and len(body) > 100,
              f"GET {path}: {st} {h.get('Content-Type')} {len(body)} bytes")
    st, h, body = get("/state")
    s = json.loads(body)
    check(st == 200 and all(k in s for k in ("vehicles", "emitters", "links", "health", "priors")),
          f"GET /state: a snapshot with keys {sorted(s)}")
    try:
        get("/nope")
        check(False, "GET /nope is refused")
    except urllib.error.HTTPError as e:
        check(e.code == 404, f"GET /nope: {e.code}")
    with urllib.request.urlopen(base + "/events", timeout=5) as r:
        frames, t0 = 0, time.monotonic()
        for line in r:
            if line.startswith(b"data: {"):
                frames += 1
            if frames >= 3 or time.monotonic() - t0 > 5:
                break
        check(r.headers.get("Content-Type", "").startswith("text/event-stream") and frames >= 3,
              f"/events streams snapshots ({frames} in {time.monotonic() - t0:.1f} s)")
finally:
    p.send_signal(signal.SIGTERM)
    try:
        rc = p.wait(10)
    except subprocess.TimeoutExpired:
        p.kill()
        rc = p.wait()
check(rc == 0, f"SIGTERM: exit {rc}")
print(f"{len(failures)} failed" if failures else "all passed")
work_dir.finish(work, bool(failures))
sys.exit(1 if failures else 0)
