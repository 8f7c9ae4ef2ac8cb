#!/usr/bin/python3
"""Texel aspect: do the texels of a regular texture keep their size and shape through a resize?

Usage: texel_aspect.py [--self-test] [--seed 1] [--cases 24] [--work DIR] [--width 50%] [--height 100%]
                       [--methods scale,crop,seam,multiop,synthesis,lqr] [--jobs 1] [--retarget PATH]

Each case is a lattice of discs (square or hexagonal, rotated by up to 30 degrees, spacing 28-60 px,
radius a quarter to 0.38 of the spacing, a little positional jitter) drawn with soft shading on a
flat, slightly noisy background, grey or colour, long side 500 px. A third of the cases fill only
the lower part of the frame, under a plain gradient sky. Everything follows from --seed.

Every method resizes every case (lqr is ImageMagick's -liquid-rescale, given the size retarget
produced). The result is segmented by the known disc and background colours; every disc-coloured
component that does not touch the border and holds at least a quarter of a source disc's area is a
texel. Its aspect is sqrt(mu20 / mu02) of its central moments: 1 for a disc, 0.5 for a disc
squeezed to half its width. A texel is whole when its area is within 0.75-1.33 of the source
disc's, its aspect within 0.9-1.1 and its solidity (area over convex hull area) at least 0.9.

Per method it prints the median texel aspect over all texels, the share of whole texels, the
texels found per source texel expected in the result's area, and the worst cases. Writes
WORK/texel_aspect.csv (one row per case and method) and WORK/sheet.png (the six cases with the
fewest whole texels for synthesis: source, then each method). Exit status: 0; 1 when a run
failed; 2 on a usage error.
"""
import argparse, csv, math, os, re, statistics, sys, time  # noqa: E401
from concurrent.futures import ThreadPoolExecutor

import cv2
import numpy as np

from object_preservation import run_command  # one resize, never raises

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
METHODS = "scale,crop,seam,multiop,synthesis,lqr"
CONVERT = "/usr/bin/convert"
LONG_SIDE = 500
WHOLE_AREA, WHOLE_ASPECT, WHOLE_SOLIDITY = (0.75, 1.33), (0.9, 1.1), 0.9


# ---------------------------------------------------------------- cases

def lab_distance(a, b):
    la = cv2.cvtColor(np.uint8([[a]]), cv2.COLOR_BGR2LAB)[0, 0].astype(float)
    lb = cv2.cvtColor(np.uint8([[b]]), cv2.COLOR_BGR2LAB)[0, 0].astype(float)
    return float(np.linalg.norm(la - lb))


def colours(rng, grey):
    """A background and a disc colour at least 40 CIELAB units apart."""
    while True:
        if grey:
            b, d = (int(v) for v in rng.integers(20, 236, 2))
            bg, disc = (b, b, b), (d, d, d)
        else:
            bg = tuple(int(v) for v in rng.integers(20, 236, 3))
            disc = tuple(int(v) for v in rng.integers(20, 236, 3))
        if lab_distance(bg, disc) >= 40:
            return bg, disc


def make_case(k, seed):
    rng = np.random.default_rng([seed, k])
    aspect = (4 / 3, 3 / 2)[k % 2]
    w, h = LONG_SIDE, int(round(LONG_SIDE / aspect))
    grey = k % 4 == 3
    bg, disc = colours(rng, grey)
    spacing = float(rng.uniform(28, 60))
    radius = spacing * float(rng.uniform(0.25, 0.38))
    hexagonal = bool(rng.integers(0, 2))
    angle = math.radians(float(rng.uniform(-30, 30)))
    partial = k % 3 == 2
    top = int(h * rng.uniform(0.3, 0.45)) if partial else 0

    img = np.empty((h, w, 3), np.float32)
    img[:] = bg
    if partial:  # a plain gradient sky above the lattice
        sky = np.array(colours(rng, grey)[0], np.float32)
        t = np.linspace(0, 1, top, dtype=np.float32)[:, None, None]
        img[:top] = sky * (1 - 0.25 * t) + np.array(bg, np.float32) * 0.25 * t
    img += rng.normal(0, 3, img.shape).astype(np.float32)

    # Disc centres on the rotated lattice, over a grid that covers the frame at any angle.
    centres = []
    n = int(math.hypot(w, h) / spacing) + 2
    ca, sa = math.cos(angle), math.sin(angle)
    for i in range(-n, n + 1):
        for j in range(-n, n + 1):
            u = (i + (0.5 if hexagonal and j % 2 else 0.0)) * spacing
            v = j * spacing * (math.sqrt(3) / 2 if hexagonal else 1.0)
            x = w / 2 + u * ca - v * sa + rng.uniform(-0.08, 0.08) * spacing
            y = h / 2 + u * sa + v * ca + rng.uniform(-0.08, 0.08) * spacing
            if -radius < x < w + radius and top + radius < y < h + radius:
                centres.append((x, y))
    # Soft shading inside each disc (lighter towards the upper left), anti-aliased rim.
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    cover = np.zeros((h, w), np.float32)
    shade = np.zeros((h, w), np.float32)
    for x, y in centres:
        x0, x1 = max(0, int(x - radius - 2)), min(w, int(x + radius + 3))
        y0, y1 = max(0, int(y - radius - 2)), min(h, int(y + radius + 3))
        if x1 <= x0 or y1 <= y0:
            continue
        dx, dy = xx[y0:y1, x0:x1] - x, yy[y0:y1, x0:x1] - y
        c = np.clip(radius + 0.5 - np.hypot(dx, dy), 0, 1)
        cover[y0:y1, x0:x1] = np.maximum(cover[y0:y1, x0:x1], c)
        shade[y0:y1, x0:x1] = np.where(c > 0, 0.12 * (dx + dy) / (2 * radius), shade[y0:y1, x0:x1])
    d = np.array(disc, np.float32) * (1 - shade[..., None])
    img = img * (1 - cover[..., None]) + d * cover[..., None]
    src = np.clip(img + 0.5, 0, 255).astype(np.uint8)
    return dict(name="%02d_%s_%s%s" % (k, "hex" if hexagonal else "square", "grey" if grey else "colour",
                                       "_partial" if partial else ""),
                src=src, bg=bg, disc=disc, area=math.pi * radius * radius, texels=len(centres),
                lattice_area=w * (h - top))


# ---------------------------------------------------------------- scoring

def texels(img, bg, disc, source_area):
    """The disc-coloured components of img off its border: (area, aspect, solidity) each."""
    u = np.array(disc, np.float32) - np.array(bg, np.float32)
    t = ((img.astype(np.float32) - np.array(bg, np.float32)) @ u) / float(u @ u)
    on = (t > 0.5).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(on, connectivity=8)
    h, w = on.shape
    found = []
    for i in range(1, n):
        x, y, bw, bh, area = stats[i]
        if area < 0.25 * source_area or x == 0 or y == 0 or x + bw == w or y + bh == h:
            continue
        blob = (labels[y:y + bh, x:x + bw] == i).astype(np.uint8)
        m = cv2.moments(blob, binaryImage=True)
        aspect = math.sqrt(m["mu20"] / m["mu02"]) if m["mu02"] > 0 else float("inf")
        contours, _ = cv2.findContours(blob, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        hull = cv2.contourArea(cv2.convexHull(np.vstack(contours)))
        found.append((int(area), aspect, area / hull if hull > 0 else 0.0))
    return found


def is_whole(t, source_area):
    area, aspect, solidity = t
    return (WHOLE_AREA[0] <= area / source_area <= WHOLE_AREA[1] and WHOLE_ASPECT[0] <= aspect <= WHOLE_ASPECT[1]
            and solidity >= WHOLE_SOLIDITY)


def score(img, case):
    found = texels(img, case["bg"], case["disc"], case["area"])
    # Texels expected in the result: the source's count scaled by the lattice's share of the area.
    expected = case["texels"] * img.shape[0] * img.shape[1] / (case["src"].shape[0] * case["src"].shape[1])
    return dict(texels=len(found), whole=sum(is_whole(t, case["area"]) for t in found),
                aspect=statistics.median(t[1] for t in found) if found else None,
                aspects=[t[1] for t in found], expected=expected)


def self_test():
    """The scorer on known answers: the source, a 2x horizontal squeeze, and broken texels."""
    ok = True
    for k in range(6):
        case = make_case(k, 7)
        src = case["src"]
        h, w = src.shape[:2]
        s0 = score(src, case)
        squeezed = cv2.resize(src, (w // 2, h), interpolation=cv2.INTER_AREA)
        s1 = score(squeezed, case)
        broken = src.copy()  # a background-coloured lattice of lines through every texel
        r = int(math.sqrt(case["area"] / math.pi))
        for x in range(0, w, max(3, r // 2)):
            cv2.line(broken, (x, 0), (x, h - 1), case["bg"], 2)
        s2 = score(broken, case)
        good = (0.97 <= s0["aspect"] <= 1.03 and s0["whole"] >= 0.9 * s0["texels"] and
                0.45 <= s1["aspect"] <= 0.55 and s1["whole"] == 0 and s2["whole"] <= 0.1 * max(1, s0["whole"]))
        print("%-26s source %.2f (%d/%d whole)  squeezed %.2f (%d whole)  cut %d whole  %s" % (
            case["name"], s0["aspect"], s0["whole"], s0["texels"], s1["aspect"], s1["whole"], s2["whole"],
            "ok" if good else "WRONG"))
        ok &= good
    print("self-test", "passed" if ok else "FAILED")
    return 0 if ok else 1


# ---------------------------------------------------------------- running the methods

def run_case(case, args):
    d = os.path.join(args.work, "cases", case["name"])
    os.makedirs(d, exist_ok=True)
    src = os.path.join(d, "src.png")
    cv2.imwrite(src, case["src"])
    rows, size = [], None
    for m in sorted(args.methods, key=lambda m: m == "lqr"):  # lqr last: it takes retarget's size
        out = os.path.join(d, m + ".png")
        if os.path.exists(out):  # a stale result from an earlier run must not count
            os.remove(out)
        if m == "lqr":
            if size is None:
                break
            cmd = [CONVERT, src, "-liquid-rescale", "%dx%d!" % size, out]
        else:
            cmd = [args.retarget, src, "-o", out, "--width", args.width, "--height", args.height,
                   "--method", m, "--quiet", "--overwrite"]
        status, dt, img = run_command(cmd, out)
        if img is not None and size is None:
            size = (img.shape[1], img.shape[0])
        s = score(img, case) if img is not None else {}
        rows.append(dict(case=case["name"], method=m, status=status, seconds=round(dt, 2), **s))
    return rows


def sheet(cases, rows, methods, path):
    by = {(r["case"], r["method"]): r for r in rows}
    ranked = sorted(cases, key=lambda c: (by.get((c["name"], "synthesis"), {}).get("whole", 0) /
                                         max(1.0, by.get((c["name"], "synthesis"), {}).get("expected", 1.0))))
    lines = []
    for c in ranked[:6]:
        tiles = [c["src"]] + [cv2.imread(os.path.join(os.path.dirname(path), "cases", c["name"], m + ".png"))
                              for m in methods]
        h = 200
        tiles = [cv2.resize(t, (max(1, t.shape[1] * h // t.shape[0]), h)) for t in tiles if t is not None]
        lines.append(np.hstack(tiles))
    if lines:
        wmax = max(line.shape[1] for line in lines)
        lines = [cv2.copyMakeBorder(line, 2, 2, 0, wmax - line.shape[1], cv2.BORDER_CONSTANT, value=(64, 64, 64))
                 for line in lines]
        cv2.imwrite(path, np.vstack(lines))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n\n", 2)[2])
    ap.add_argument("--self-test", action="store_true", help="check the scorer on known answers and exit")
    ap.add_argument("--seed", type=int, default=1, help="seed of the lattices (1)")
    ap.add_argument("--cases", type=int, default=24, help="number of lattices (24)")
    ap.add_argument("--work", default="/tmp/texel_aspect", help="directory for cases and results (/tmp/texel_aspect)")
    ap.add_argument("--methods", default=METHODS, help="comma-separated (%s)" % METHODS)
    ap.add_argument("--width", default="50%", help="target width, pixels or percent (50%%)")
    ap.add_argument("--height", default="100%", help="target height, pixels or percent (100%%)")
    ap.add_argument("--jobs", type=int, default=1, help="cases run in parallel (1)")
    ap.add_argument("--retarget", default=os.path.join(ROOT, "build", "core", "cli", "retarget"), help="retarget binary")
    args = ap.parse_args()
    if args.self_test:
        return self_test()
    args.methods = [m for m in args.methods.split(",") if m]
    bad = [m for m in args.methods if m not in METHODS.split(",")]
    size_ok = all(re.fullmatch(r"[0-9]+(\.[0-9]+)?%?", v) for v in (args.width, args.height))
    if bad or not args.methods or args.cases < 1 or args.jobs < 1 or not size_ok:
        print("texel_aspect.py: bad --methods, --cases, --jobs, --width or --height", file=sys.stderr)
        return 2
    if not os.access(args.retarget, os.X_OK):
        print("texel_aspect.py: no retarget binary at %s (build first)" % args.retarget, file=sys.stderr)
        return 2
    if "lqr" in args.methods and not os.access(CONVERT, os.X_OK):
        print("texel_aspect.py: lqr needs ImageMagick's %s; skipping lqr" % CONVERT, file=sys.stderr)
        args.methods.remove("lqr")
    os.makedirs(args.work, exist_ok=True)
    t0 = time.monotonic()
    cases = [make_case(k, args.seed) for k in range(args.cases)]
    with ThreadPoolExecutor(args.jobs) as pool:
        rows = [r for rs in pool.map(lambda c: run_case(c, args), cases) for r in rs]

    fields = ["case", "method", "status", "seconds", "texels", "whole", "expected", "aspect"]
    with open(os.path.join(args.work, "texel_aspect.csv"), "w", newline="") as f:
        wr = csv.DictWriter(f, fieldnames=fields, extrasaction="ignore")
        wr.writeheader()
        wr.writerows(rows)

    print("%d lattices at --width %s --height %s; a texel is whole at area 0.75-1.33, aspect 0.9-1.1, "
          "solidity >= 0.9" % (len(cases), args.width, args.height))
    print("%-10s %14s %8s %16s %7s   %s" % ("method", "median aspect", "whole", "found/expected", "failed",
                                           "fewest whole (case: whole/expected)"))
    failed_any = False
    for m in sorted(args.methods, key=args.methods.index):
        mine = [r for r in rows if r["method"] == m]
        done = [r for r in mine if r["status"] == "ok"]
        failed_any |= len(done) < len(mine)
        aspects = [a for r in done for a in r["aspects"]]
        found = sum(r["texels"] for r in done)
        whole = sum(r["whole"] for r in done)
        expected = sum(r["expected"] for r in done)
        worst = sorted(done, key=lambda r: r["whole"] / max(1.0, r["expected"]))[:3]
        print("%-10s %14s %7.0f%% %16.2f %7d   %s" % (
            m, "%.3f" % statistics.median(aspects) if aspects else "n/a",
            100.0 * whole / max(1, found), found / max(1.0, expected), len(mine) - len(done),
            ", ".join("%s: %d/%.0f" % (r["case"], r["whole"], r["expected"]) for r in worst)))
    for r in rows:
        if r["status"] != "ok":
            print("  %s %s: %s" % (r["case"], r["method"], r["status"]))
    sheet(cases, rows, args.methods, os.path.join(args.work, "sheet.png"))
    print("results: %s; sheet: %s; %.0f s" % (os.path.join(args.work, "texel_aspect.csv"),
                                              os.path.join(args.work, "sheet.png"), time.monotonic() - t0))
    return 1 if failed_any else 0


if __name__ == "__main__":
    sys.exit(main())
