#!/usr/bin/env python3
"""Figures of the upsampling benchmark (issue 21), with matplotlib's Agg backend:

    /usr/bin/python3 python/tools/plot_upsampling.py docs/quality/upsampling-quality.json \\
        [--speed speed.json] [--schedules 30fps,240fps,random] [--out-dir docs/images]

upsampling-error.png: from upsample_quality.py's JSON, two panels: (a) per method against the
target frame rate, the world-joint error against the ground truth (mean, log scale) of toho_inr
and of the toho30_* interpolations (gt30_*: the same interpolations of the ground truth's 30 fps,
for scale); (b) against the base rate (the keys' rate), the toho{B}_* interpolations' joint
distance to toho_inr at the same frames (mean, cm, log scale) at the 120 fps targets (the
largest target rate when 120 is not one), with gt{B}_*'s error to the ground truth dashed and
toho_inr's own error to the ground truth as a grey line. upsampling-speed.png (with --speed, {"results": [{"device", "motions", "schedule",
"evaluate_frames_per_second", "end_to_end_frames_per_second"}]}): frames/s against the number of
motions, log-log, one line per device x schedule (--schedules: only these).

--tables FILE writes the markdown tables docs/UPSAMPLING.md quotes: quality per method and target
rate, and (with --speed) frames/s per device, motions and schedule with the ratio to PyTorch."""
import argparse
import json
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

KIND_STYLE = {"slerp": ("v", "--"), "catmull_rom": ("s", "-"), "cubic": ("D", ":")}  # marker, line
SOURCE_COLOR = {"toho": "C0", "gt": "C2"}
PANEL_B_FPS = 120.0


def style(row):
    if row["method"] == "toho_inr":
        return dict(color="C3", marker="o", ls="-")
    marker, ls = KIND_STYLE.get(row.get("interpolation"), ("o", "-"))
    return dict(color=SOURCE_COLOR.get(row.get("keys")), marker=marker, ls=ls)


def rate_axis(a, rates, label):
    a.set_xscale("log", base=2)
    a.set_xticks(rates, [f"{f:g}" for f in rates])
    a.minorticks_off()
    a.set_xlabel(label)
    a.grid(alpha=0.3, which="both")


def plot_error(q, path):
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(12, 4.6))
    rows = q["rows"]
    # (a) error to the ground truth against the target rate: toho_inr and the 30 fps base
    for m in dict.fromkeys(r["method"] for r in rows):
        mine = sorted((r for r in rows if r["method"] == m), key=lambda r: r["fps"])
        if m != "toho_inr" and mine[0].get("base_fps") != 30.0:
            continue
        err = [(r["fps"], r["joint_error_mean_cm"]) for r in mine if r["joint_error_mean_cm"] > 1e-3]  # 30 fps gt30: 0
        if err:
            ax.plot(*zip(*err), label=m, **style(mine[0]))
    rate_axis(ax, sorted({r["fps"] for r in rows}), "target frame rate (fps)")
    ax.set_yscale("log")
    ax.set_ylabel("cm")
    ax.set_title("(a) world-joint error vs ground truth, mean; keys at 30 fps\n"
                 "(toho_inr and toho30_* overlap; gt30 at 30 fps: 0, not drawn)", fontsize=9)
    ax.legend(fontsize=8)
    # (b) distance to toho's INR against the base rate, at one target rate
    fps_all = sorted({r["fps"] for r in rows})
    fb = PANEL_B_FPS if PANEL_B_FPS in fps_all else fps_all[-1]
    at = [r for r in rows if r["fps"] == fb and r.get("base_fps")]
    for (src, kind) in dict.fromkeys((r["keys"], r["interpolation"]) for r in at):
        mine = sorted((r for r in at if (r["keys"], r["interpolation"]) == (src, kind)), key=lambda r: r["base_fps"])
        if src == "toho":
            pts, label = [(r["base_fps"], r["to_inr_mean_cm"]) for r in mine], f"toho{{B}}_{kind}: to toho_inr"
            st = style(mine[0])
        else:
            pts, label = [(r["base_fps"], r["joint_error_mean_cm"]) for r in mine], f"gt{{B}}_{kind}: to ground truth"
            st = dict(style(mine[0]), ls="--", alpha=0.6, lw=1)
        pts = [p for p in pts if p[1] > 0]
        if pts:
            bx.plot(*zip(*pts), label=label, **st)
    inr = [r for r in rows if r["fps"] == fb and r["method"] == "toho_inr"]
    if inr:
        bx.axhline(inr[0]["joint_error_mean_cm"], color="0.5", lw=1, ls="-.",
                   label=f"toho_inr: to ground truth ({inr[0]['joint_error_mean_cm']:.1f} cm)")
    rate_axis(bx, sorted({r["base_fps"] for r in at}), "base rate: the keys' frame rate (fps)")
    bx.set_yscale("log")
    bx.set_ylabel("cm")
    bx.set_title(f"(b) interpolation of B fps keys at {fb:g} fps targets: joint distance to\n"
                 "toho's INR at the same frames, mean (does not depend on the model's accuracy)", fontsize=9)
    bx.legend(fontsize=7)
    fig.suptitle(f"upsampling: toho's INR vs interpolation of keys, {q['requests']} held-out requests", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def plot_speed(s, path, schedules=None):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    res = [r for r in s["results"] if not schedules or r["schedule"] in schedules]
    lines = sorted({(r["device"], r["schedule"]) for r in res})
    devices = sorted({d for d, _ in lines})
    markers = dict(zip(sorted({sc for _, sc in lines}), "osD^vP*X"))
    for ax, key, title in zip(axes, ("evaluate_frames_per_second", "end_to_end_frames_per_second"),
                              ("INR evaluation", "end to end")):
        for dev, sch in lines:
            # PyTorch has no end-to-end figure (no body, object or export): its rows lack the key.
            pts = sorted((r["motions"], r[key]) for r in res if (r["device"], r["schedule"]) == (dev, sch) and key in r)
            if not pts:
                continue
            ax.plot(*zip(*pts), marker=markers[sch], color=f"C{devices.index(dev)}", label=f"{dev}, {sch}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("motions")
        ax.set_title(title, fontsize=10)
        ax.grid(alpha=0.3, which="both")
    axes[0].set_ylabel("frames / s")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def quality_table(q):
    rates = [r for r in q["rates"] if r != 30.0]
    rows = [r for r in q["rows"] if r["fps"] in rates]
    methods = [m for m in q["methods"] if any(r["method"] == m for r in rows)]
    head = "| method | " + " | ".join(f"{r:g} fps: error mean / p95 cm, accel ratio, to INR cm" for r in rates) + " |"
    lines = [head, "|---|" + "---|" * len(rates)]
    for m in methods:
        cells = []
        for rate in rates:
            r = next(x for x in rows if x["method"] == m and x["fps"] == rate)
            to_inr = f"{r['to_inr_mean_cm']:.4f}" if "to_inr_mean_cm" in r else "-"
            cells.append(f"{r['joint_error_mean_cm']:.3f} / {r['joint_error_p95_cm']:.2f}, "
                         f"{r['accel_ratio']:.3f}, {to_inr}")
        lines.append(f"| {m} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def speed_table(s):
    res = s["results"]
    torch = {(r["motions"], r["schedule"]): r for r in res if r["device"] == "pytorch"}
    schedules = sorted({r["schedule"] for r in res}, key=lambda x: (x == "random", float(x[:-3]) if x != "random" else 0))
    lines = ["| device | motions | " + " | ".join(f"{sc}: evaluate (x PyTorch) / end to end" for sc in schedules) + " |",
             "|---|---|" + "---|" * len(schedules)]
    for dev in sorted({r["device"] for r in res}, key=lambda d: (d == "pytorch", d)):
        for n in sorted({r["motions"] for r in res if r["device"] == dev}):
            cells = []
            for sc in schedules:
                r = next((x for x in res if (x["device"], x["motions"], x["schedule"]) == (dev, n, sc)), None)
                if r is None:
                    cells.append("-")
                    continue
                ev = r["evaluate_frames_per_second"]
                ref = torch.get((n, sc))
                ratio = f" ({ev / ref['evaluate_frames_per_second']:.1f}x)" if ref and dev != "pytorch" else ""
                e2e = r.get("end_to_end_frames_per_second", r.get("inbetween_frames_per_second"))
                tag = "" if "end_to_end_frames_per_second" in r else " (inbetweener only)"
                cells.append(f"{ev / 1000:.0f}k{ratio} / {e2e / 1000:.1f}k{tag}")
            lines.append(f"| {dev} | {n} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("quality", help="upsample_quality.py --json output")
    ap.add_argument("--speed", help="a speed JSON ({'results': [...]}) for upsampling-speed.png")
    ap.add_argument("--tables", help="write the markdown tables to this file")
    ap.add_argument("--schedules", default="", help="--speed: only these schedules (comma-separated; default all)")
    ap.add_argument("--out-dir", default=os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__)))), "docs", "images"), help="where the PNGs go (default docs/images)")
    args = ap.parse_args(argv)
    os.makedirs(args.out_dir, exist_ok=True)
    with open(args.quality) as f:
        path = os.path.join(args.out_dir, "upsampling-error.png")
        plot_error(json.load(f), path)
        print(f"wrote {path}")
    speed = None
    if args.speed:
        with open(args.speed) as f:
            speed = json.load(f)
        path = os.path.join(args.out_dir, "upsampling-speed.png")
        plot_speed(speed, path, [x for x in args.schedules.split(",") if x])
        print(f"wrote {path}")
    if args.tables:
        with open(args.quality) as f:
            text = "### Quality\n\n" + quality_table(json.load(f)) + "\n"
        if speed is not None:
            text += "\n### Speed (frames/s)\n\n" + speed_table(speed) + "\n"
        with open(args.tables, "w") as f:
            f.write(text)
        print(f"wrote {args.tables}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
