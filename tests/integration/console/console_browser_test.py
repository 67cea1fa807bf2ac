#!/usr/bin/python3
"""meshsense-console in a real browser (issue 13): a short mission over the emulated mesh at 10x
with --console, Debian's headless Chromium driven by Selenium. Checks that aircraft markers move,
an emitter's 2-sigma ellipse shrinks, a SIGKILLed service turns red within 3 s, nothing in the page
fetches off this machine, the page loads in < 1 s and a change reaches the screen in < 1 s; saves a
screenshot. Usage: console_browser_test.py BIN_DIR SOURCE_DIR [SCREENSHOT.png]"""
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "support"))
import work_dir  # noqa: E402  (tests/support/work_dir.py)

bin_dir, src = sys.argv[1], sys.argv[2]
screenshot_copy = sys.argv[3] if len(sys.argv) > 3 else os.environ.get("MESHSENSE_CONSOLE_SCREENSHOT")
CHROMIUM, DRIVER = "/usr/bin/chromium", "/usr/bin/chromedriver"

def skip(why):
    print("SKIP: " + why)
    sys.exit(77)

if os.geteuid() != 0 or subprocess.run(["ip", "netns", "list"], capture_output=True).returncode:
    skip("needs root and ip netns (network namespaces)")
if not (os.path.exists(CHROMIUM) and os.path.exists(DRIVER)):
    skip("needs Debian's chromium and chromium-driver")
try:
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service
except ImportError:
    skip("needs python3-selenium")

failures = []
def check(ok, what):
    print(("PASS: " if ok else "FAIL: ") + what, flush=True)
    if not ok:
        failures.append(what)

# A free port on this machine's loopback for the console.
with socket.socket() as s:
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
url = f"http://127.0.0.1:{port}/"
work = tempfile.mkdtemp(prefix="meshsense-console-")
out = f"{work}/mission"
cmd = [f"{bin_dir}/meshsense-mission", "run", f"{src}/deploy/scenarios/single-near.yaml", "--out", out,
       "--speed", "10", "--mesh", "netns", "--seed", "1", "--duration", "600",
       "--console", f"127.0.0.1:{port}"]
print(" ".join(cmd), flush=True)
mission = subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True)
lines, console_up = [], threading.Event()
def read_stderr():
    for line in mission.stderr:
        lines.append(line)
        if f"console on {url}" in line:
            console_up.set()
threading.Thread(target=read_stderr, daemon=True).start()

def service_pids(name, node):
    """Host PIDs of this mission's meshsense-<name> --node-id <node> (not their unshare wrappers)."""
    pids = []
    for d in os.listdir("/proc"):
        if not d.isdigit():
            continue
        try:
            argv = open(f"/proc/{d}/cmdline", "rb").read().split(b"\0")
        except OSError:
            continue
        if (argv and os.path.basename(argv[0]) == f"meshsense-{name}".encode() and
                out.encode() in b" ".join(argv) and b"--node-id" in argv and
                argv[argv.index(b"--node-id") + 1] == str(node).encode()):
            pids.append(int(d))
    return pids

driver = None
try:
    check(console_up.wait(60), f"mission printed the console URL {url}")
    opts = webdriver.ChromeOptions()
    opts.binary_location = CHROMIUM
    for flag in ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--window-size=1400,1250", f"--user-data-dir={work}/chromium"]:
        opts.add_argument(flag)
    opts.set_capability("goog:loggingPrefs", {"performance": "ALL"})
    driver = webdriver.Chrome(service=Service(DRIVER), options=opts)
    driver.set_page_load_timeout(10)
    js = driver.execute_script

    driver.get_log("performance")  # drop what the browser did before it opened the page
    def navigation():
        n = js("return performance.getEntriesByType('navigation')[0].toJSON();")
        return (n["loadEventEnd"] - n["startTime"], n["connectEnd"] - n["startTime"],
                n["responseStart"] - n["startTime"], n["domContentLoadedEventEnd"] - n["startTime"])
    # The first navigation of a fresh browser also starts its renderer process; the page itself is
    # what a reload measures. Both are reported; the target (< 1 s) is checked on the reload, and
    # the first may take at most 5 s (on a machine this loaded it took up to 1.8 s).
    driver.get(url)
    first_load = navigation()
    driver.get(url)
    load = navigation()
    # The ellipses' sizes are sampled by the page itself from here on (every 50 ms, the largest
    # per emitter and estimator kept): the first ellipse is often drawn before this test gets to
    # it, and on a busy machine the one it first sees has already converged.
    js("window.__largest = {}; setInterval(() => { for (const e of document.querySelectorAll("
       "'ellipse.estimate[data-emitter]')) { const k = e.dataset.emitter + '/' + e.dataset.estimator; "
       "window.__largest[k] = Math.max(window.__largest[k] || 0, +e.dataset.a); } }, 50);")
    fmt = lambda t: f"{t[0]:.0f} ms (connected {t[1]:.0f}, first byte {t[2]:.0f}, DOM content loaded {t[3]:.0f})"
    check(0 < first_load[0] < 5000, f"first page load of a fresh browser {fmt(first_load)} < 5000 ms")
    check(0 < load[0] < 1000, f"page load {fmt(load)} < 1000 ms")

    def wait_for(what, fn, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            v = fn()
            if v:
                return v
            time.sleep(0.05)
        return None

    def aircraft():
        return js("return [...document.querySelectorAll('g.aircraft')].map(g => "
                  "[+g.dataset.vehicle, +g.dataset.x, +g.dataset.y]);")
    first = wait_for("aircraft", aircraft, 30)
    check(bool(first), f"aircraft markers on the map: {first}")
    def moved():
        now = aircraft()
        return now and first and any(((a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2) ** 0.5 > 20
                                     for a in now for b in first if a[0] == b[0])
    check(bool(wait_for("moved", moved, 20)), "an aircraft marker moved more than 20 m")
    frames0, t0 = js("return window.consoleStats.frames;"), time.monotonic()
    got = wait_for("frames", lambda: js("return window.consoleStats.frames;") >= frames0 + 8, 10)
    rate = 8 / (time.monotonic() - t0) if got else 0
    check(rate >= 2, f"updates at {rate:.1f} Hz >= 2 Hz")

    def ellipse():
        return js("const e = document.querySelector('ellipse.estimate[data-emitter]'); "
                  "return e ? [e.dataset.emitter, e.dataset.estimator, +e.dataset.a] : null;")
    e0 = wait_for("ellipse", ellipse, 30)
    check(bool(e0), f"an emitter ellipse is drawn: {e0}")
    def shrunk():
        largest = js("return window.__largest[arguments[0] + '/' + arguments[1]] || null;", e0[0], e0[1])
        a = js("const e = document.querySelector(`ellipse.estimate[data-emitter='${arguments[0]}']"
               "[data-estimator='${arguments[1]}']`); return e ? +e.dataset.a : null;", e0[0], e0[1])
        if largest is not None and largest > e0[2]:
            e0[2] = largest
        return a if a is not None and a < 0.7 * e0[2] else None
    e1 = wait_for("shrink", shrunk, 40) if e0 else None
    check(bool(e1), f"emitter {e0 and e0[0]}'s {e0 and e0[1]} 2-sigma ellipse shrank: "
                    f"{e0 and round(e0[2], 1)} m (the largest drawn) -> {e1} m")

    # SIGKILL the ground station's link monitor and keep it down (the mission's supervisor
    # restarts it, as systemd would) until its row turns red.
    row = "#health tr[data-node='0'][data-service='linkmon']"
    check(bool(wait_for("row", lambda: js(f"return document.querySelector(\"{row}\")?.dataset.stale === 'false';"), 10)),
          "the ground linkmon's health row is there and not stale")
    victims = service_pids("linkmon", 0)
    check(len(victims) == 1, f"found the ground linkmon process {victims}")
    # The page notes when it drew each row red (Date.now(), the wall clock this test shares);
    # the test's own polling through the driver only bounds how long it looks.
    t_kill, kill_wall_ms = time.monotonic(), time.time() * 1000
    red_after = None
    while time.monotonic() - t_kill < 8:
        for pid in service_pids("linkmon", 0):
            try:
                os.kill(pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        since = js("return window.consoleStats.staleSince['0/linkmon'];")
        if since is not None:
            red_after = (since - kill_wall_ms) / 1000
            break
        time.sleep(0.02)
    check(red_after is not None and red_after <= 3.0,
          f"SIGKILLed service drawn red {red_after if red_after is None else round(red_after, 2)} s after the kill (<= 3 s)")
    cls = js(f"return document.querySelector(\"{row}\").className;")
    check("stale" in cls, f"its row has the red 'stale' class ({cls})")
    back = wait_for("back", lambda: js(f"const r = document.querySelector(\"{row}\"); "
                                       "return r && r.dataset.stale === 'false' && +r.children[4].textContent >= 1;"), 20)
    check(bool(back), "it came back (restarted by the supervisor) and the table counts the restart")

    st = js("return window.consoleStats;")
    lat = sorted(st["latencies"])
    if lat:
        p50, p95, worst = lat[len(lat) // 2], lat[int(0.95 * (len(lat) - 1))], lat[-1]
        check(p95 < 1000, f"change to screen: p50 {p50:.0f} ms, p95 {p95:.0f} ms, max {worst:.0f} ms "
                          f"over {len(lat)} frames (p95 < 1000 ms)")
    else:
        check(False, "no latency measured")

    # Nothing fetched from anywhere but this machine: the page's own resource entries and every
    # network request in Chrome's log (chrome:// pages of the browser itself, such as the new-tab
    # page of a fresh profile, are not network requests).
    local = re.compile(r"^(https?|wss?)://(127\.\d+\.\d+\.\d+|localhost)(:\d+)?/")
    network = re.compile(r"^(https?|wss?|ftp)://")
    entries = js("return performance.getEntries().filter(e => e.name.includes('://')).map(e => e.name);")
    log = [json.loads(m["message"])["message"] for m in driver.get_log("performance")]
    sent = [m["params"] for m in log if m["method"] == "Network.requestWillBeSent"]
    page = [p["request"]["url"] for p in sent if p.get("documentURL", "").startswith(url)]
    requested = [p["request"]["url"] for p in sent if network.match(p["request"]["url"])]
    off = sorted({u for u in entries + requested if not local.match(u)})
    check(len(page) >= 4 and not off,
          f"every request is on this machine (the page's {len(page)}: {sorted(set(page))}; "
          f"{len(requested)} network requests in all; off-machine: {off})")

    shot = f"{out}/console.png"
    driver.save_screenshot(shot)
    print(f"screenshot {shot}")
    if screenshot_copy:
        shutil.copy(shot, screenshot_copy)
finally:
    if driver:
        driver.quit()
    if mission.poll() is None:
        mission.send_signal(signal.SIGINT)
        try:
            mission.wait(60)
        except subprocess.TimeoutExpired:
            mission.kill()
            mission.wait()
    print("".join(lines[-15:]))

left = subprocess.run(["pgrep", "-f", out], capture_output=True, text=True).stdout.split()
check(not left, f"no process of the mission left running ({left})")
with socket.socket() as s:
    check(s.connect_ex(("127.0.0.1", port)) != 0, "the console's port is closed after the mission")
print(f"{len(failures)} failed" if failures else "all passed")
work_dir.finish(work, bool(failures))
sys.exit(1 if failures else 0)
