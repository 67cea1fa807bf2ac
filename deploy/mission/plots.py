#!/usr/bin/env python3
"""Draws a mission's pictures from DIR/timeseries.json (written by meshsense-mission):

  mission.png  trajectories, emitters, final estimates with 2-sigma ellipses, the base (Fig. 6.14-6.21)
  errors.png   position error and its 2-sigma bound against time, per emitter (Fig. 6.15, 6.17)
  links.png    per aircraft: delivery of its route to the base (truth, measured packets, heartbeats)
               and of its direct link against time, relay hops and measurements not delivered live;
               last row: measured against truth delivery of every link and route (Fig. 6.16-6.22)

usage: plots.py DIR
"""
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Ellipse  # noqa: E402


def ellipse(cov, x, y, color):
    a, b, c = cov
    tr, det = a + c, a * c - b * b
    disc = math.sqrt(max(tr * tr / 4 - det, 0))
    l1, l2 = tr / 2 + disc, max(tr / 2 - disc, 0)
    ang = math.degrees(0.5 * math.atan2(2 * b, a - c))
    # x is North, y East: plot East on the horizontal axis.
    return Ellipse((y, x), 2 * 2 * math.sqrt(l2), 2 * 2 * math.sqrt(l1), angle=-ang, fill=False, color=color, lw=1.5)


def main(out):
    ts = json.load(open(f"{out}/timeseries.json"))
    colors = plt.rcParams["axes.prop_cycle"].by_key()["color"]

    fig, ax = plt.subplots(figsize=(8, 8))
    for i, (vid, tr) in enumerate(sorted(ts.get("trajectories", {}).items())):
        ax.plot(tr["y"], tr["x"], "-", color=colors[i % len(colors)], lw=1, label=f"aircraft {vid}")
        if tr["x"]:
            ax.plot(tr["y"][0], tr["x"][0], "o", color=colors[i % len(colors)])
    base = ts["base"]
    ax.plot(base[1], base[0], "ks", ms=10, label="base (fusion center)")
    for e in ts.get("emitters", []):
        ax.plot(e["y"], e["x"], "r*", ms=14)
        ax.annotate(f"emitter {e['id']}", (e["y"], e["x"]), textcoords="offset points", xytext=(6, 6))
        est = ts.get("estimates", {}).get(str(e["id"]), {})
        series = est.get("batch") or est.get("ukf") or []
        if series:
            f = series[-1]
            ax.plot(f["y"], f["x"], "kx", ms=10)
            ax.add_patch(ellipse(f["cov"], f["x"], f["y"], "k"))
        ukf = est.get("ukf", [])
        if ukf:
            ax.plot([p["y"] for p in ukf], [p["x"] for p in ukf], ".", color="gray", ms=2)
    ax.set_xlabel("East [m]")
    ax.set_ylabel("North [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    ax.set_title(f"{ts['scenario']}: trajectories, final estimates (x) with 2-sigma ellipses")
    fig.tight_layout()
    fig.savefig(f"{out}/mission.png", dpi=110)
    plt.close(fig)

    ems = ts.get("emitters", [])
    fig, axes = plt.subplots(max(1, len(ems)), 1, figsize=(9, 3.2 * max(1, len(ems))), squeeze=False)
    for ax, e in zip(axes[:, 0], ems):
        est = ts.get("estimates", {}).get(str(e["id"]), {})
        for kind, style in (("ukf", "-"), ("batch", "o")):
            s = est.get(kind, [])
            if s:
                ax.plot([p["t"] for p in s], [p["err"] for p in s], style, label=f"{kind} error", ms=3)
                ax.plot([p["t"] for p in s], [p["bound"] for p in s], "--", lw=1, label=f"{kind} 2-sigma bound")
        ax.axvline(ts["duration_s"], color="gray", lw=0.8)
        ax.set_ylabel("position error [m]")
        ax.set_title(f"emitter {e['id']}")
        ax.set_yscale("log")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    axes[-1, 0].set_xlabel("time [s] (grey line: end of flight; after it, backfill)")
    fig.tight_layout()
    fig.savefig(f"{out}/errors.png", dpi=110)
    plt.close(fig)

    links_png(ts, out)


def windowed(drops, vid, window_s=10.0):
    """Measured end-to-end delivery of the aircraft's packets to the base, per window: the e2e
    counters of an entry cover the interval since the previous entry."""
    t, p, sent, got, start = [], [], 0, 0, None
    for d in drops:
        c = d.get("e2e", {}).get(vid)
        if start is None:
            start = d["t"]
        if c:
            sent, got = sent + c[0], got + c[1]
        if d["t"] - start >= window_s:
            if sent > 0:
                t.append(0.5 * (start + d["t"]))
                p.append(got / sent)
            sent, got, start = 0, 0, d["t"]
    return t, p


def links_png(ts, out):
    vids = sorted(ts.get("trajectories", {}).keys(), key=int)
    drops = [d for d in ts.get("drops", []) if d.get("t", 0) >= 0]
    counters = ts.get("counters", [])
    rows = max(1, len(vids)) + 1
    fig, axes = plt.subplots(rows, 2, figsize=(14, 3 * rows), squeeze=False,
                             gridspec_kw={"width_ratios": [2, 1]})
    for row, vid in enumerate(vids):
        ax = axes[row, 0]
        t = [d["t"] for d in drops]
        ax.plot(t, [d.get("beta", {}).get(vid, 1.0) for d in drops], "-",
                label="route to base, truth (product of its links)")
        ax.plot(t, [d.get("direct", {}).get(vid, 1.0) for d in drops], "-", color="gray", lw=0.8,
                label="direct link, truth")
        wt, wp = windowed(drops, vid)
        if wt:
            ax.plot(wt, wp, ".", ms=4, label="route to base, measured packets (10 s)")
        ls = ts.get("link_status", {}).get(vid, [])
        if ls:
            ax.plot([p[0] for p in ls], [p[1] for p in ls], ":", label="heartbeat delivery (linkmon)")
        ax.set_ylim(-0.05, 1.05)
        ax.set_ylabel("delivery probability")
        ax.set_title(f"aircraft {vid}: delivery to the base")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize=7)
        ax = axes[row, 1]
        if any("hops" in d for d in drops):
            ax.step(t, [d.get("hops", {}).get(vid, 1) for d in drops], where="post", color="k",
                    label="hops on its route")
        ax.set_ylabel("hops to base")
        ax.set_ylim(0, max(2, max((d.get("hops", {}).get(vid, 1) for d in drops), default=1) + 1))
        ax2 = ax.twinx()
        if counters:
            ct = [c["t"] for c in counters]
            dropped = [max(0, c.get("taken", {}).get(vid, 0) - c.get("live", {}).get(vid, 0)) for c in counters]
            ax2.plot(ct, dropped, "r-", lw=1, label="measurements not delivered live")
            ax2.set_ylabel("not live (cumulative)", color="r")
        ax.set_title(f"aircraft {vid}: relay hops")
        ax.grid(True, alpha=0.3)
    # Every link and route: measured against truth delivery, per mesh update with traffic.
    ax = axes[-1, 0]
    pts_t, pts_m, sizes = [], [], []
    for prev, cur in zip(drops, drops[1:]):
        for name, (acc, drop) in cur.get("rx", {}).items():
            a, b = name.split(">")
            key = f"{min(int(a), int(b))}-{max(int(a), int(b))}"
            n = acc + drop
            if n >= 5 and key in prev.get("links", {}):
                pts_t.append(prev["links"][key])
                pts_m.append(acc / n)
                sizes.append(min(30, 2 + n / 20))
    if pts_t:
        ax.scatter(pts_t, pts_m, s=sizes, alpha=0.3, label="links (per mesh update, >= 5 packets)")
    rt, rm = [], []
    for prev, cur in zip(drops, drops[1:]):
        for vid, c in cur.get("e2e", {}).items():
            if c[0] >= 5:
                rt.append(prev.get("beta", {}).get(vid, 0.0))
                rm.append(c[1] / c[0])
    if rt:
        ax.scatter(rt, rm, s=8, marker="x", alpha=0.5, color="k", label="routes to base")
    ax.plot([0, 1], [0, 1], "r--", lw=1)
    ax.set_xlabel("truth delivery")
    ax.set_ylabel("measured delivery")
    ax.set_title("emulated mesh: measured against truth (hop by hop)")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper left", fontsize=7)
    axes[-1, 1].axis("off")
    for row in range(len(vids)):
        axes[row, 0].set_xlabel("time [s]")
    fig.tight_layout()
    fig.savefig(f"{out}/links.png", dpi=100)
    plt.close(fig)


if __name__ == "__main__":
    main(sys.argv[1])
