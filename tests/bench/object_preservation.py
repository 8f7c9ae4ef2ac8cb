#!/usr/bin/python3
"""Object preservation: does retargeting keep small distinct objects intact?

Usage: object_preservation.py [--self-test] [--seed 1] [--work DIR] [--methods scale,crop,seam,multiop,synthesis,lqr]
                              [--width 50%] [--cases N] [--jobs 1] [--retarget PATH] [--out CSV]

Each case is one background (a texture photo, a bundled sample or a procedural texture) with one
procedurally drawn object whose mask is exact. Every method resizes the case; the object counts as
kept when its masked template, at the source scale, is found in the result with zero-mean normalized
cross-correlation >= 0.9 (colour: means removed per channel over the mask, products summed over all
three channels). Backgrounds are split into "dev" and "held-out" halves by a fixed hash of their
name. Writes a CSV and one contact sheet of the worst 12 cases per method into the work directory.
"""
import argparse, csv, glob, hashlib, math, os, re, statistics, subprocess, sys, time, zlib
from concurrent.futures import ThreadPoolExecutor

import cv2
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
PHOTOS = os.path.join(ROOT, "..", "shared", "data", "photos")
CATEGORIES = ("pure_texture", "texture+smooth_regions", "texture+object")
METHODS = "scale,crop,seam,multiop,synthesis,lqr"
KINDS = ("sign", "disc", "ball", "creature", "pole", "flower", "leaf", "ladybug")
CONVERT = "/usr/bin/convert"
KEEP, TIMEOUT, LONG_SIDE, BORDER = 0.9, 120, 500, 4


# ---------------------------------------------------------------- objects (exact masks)

def distinct_colour(rng, avoid, min_dist=90.0):
    """A random colour at least min_dist (RGB distance) from every colour in avoid."""
    for _ in range(500):
        c = rng.integers(0, 256, 3)
        if all(np.linalg.norm(c - np.asarray(a, float)) >= min_dist for a in avoid):
            return tuple(int(v) for v in c)
    return tuple(int(255 - v) for v in avoid[0])


def draw_object(kind, rng, s, img_h, bg):
    """Draws one object about s px across; returns (colour patch, mask) cropped to the mask.
    Every primitive is drawn with LINE_8 on the patch and (where it adds area) on the mask, so the
    mask is exactly the object's pixels. Objects carry internal contrast so that NCC is defined."""
    dark = tuple(int(v) for v in rng.integers(0, 45, 3))
    c1 = distinct_colour(rng, [bg, dark])  # away from near-black too, so shading and dark details show
    c2 = distinct_colour(rng, [c1])
    L8 = cv2.LINE_8
    if kind == "pole":  # thin structure: 2-5 px wide, 30-50% of the height, banded, with a crossbar
        pw, length = int(rng.integers(2, 6)), int(round(img_h * rng.uniform(0.3, 0.5)))
        bar_w, bar_t = max(s, 3 * pw), int(rng.integers(2, 5))
        h, w = length, bar_w
    elif kind == "sign":
        h, w = max(9, int(round(s * rng.uniform(0.45, 0.6)))), s
    else:
        h = w = s
    img, mask = np.zeros((h, w, 3), np.uint8), np.zeros((h, w), np.uint8)

    def both(fn, colour):  # the same primitive on the patch and on the mask
        fn(img, colour)
        fn(mask, 255)

    r, cx, cy = s // 2, w // 2, h // 2
    if kind == "sign":
        word = str(rng.choice(["OPEN", "EXIT", "CAFE", "STOP", "SALE", "TAXI"]))
        both(lambda a, c: cv2.rectangle(a, (0, 0), (w - 1, h - 1), c, -1, L8), c1)
        cv2.rectangle(img, (0, 0), (w - 1, h - 1), c2, 1, L8)
        font, thick = cv2.FONT_HERSHEY_SIMPLEX, 1 if s < 50 else 2
        (tw, th), base = cv2.getTextSize(word, font, 1.0, thick)
        scale = min((w - 4) / tw, (h - 4) / (th + base))
        (tw, th), base = cv2.getTextSize(word, font, scale, thick)
        cv2.putText(img, word, ((w - tw) // 2, (h + th) // 2), font, scale, c2, thick, L8)
    elif kind == "disc":  # stripes at a random angle, cut out by a circle
        yy, xx = np.mgrid[0:h, 0:w]
        a, period = rng.uniform(0, np.pi), max(4.0, s / rng.uniform(3, 6))
        band = ((xx * np.cos(a) + yy * np.sin(a)) // (period / 2)).astype(int) % 2 == 1
        img[:] = np.where(band[..., None], np.array(c1, np.uint8), np.array(c2, np.uint8))
        cv2.circle(mask, (cx, cy), r, 255, -1, L8)
    elif kind == "ball":  # shaded sphere: dark rim, lit body offset up-left, a highlight
        both(lambda a, c: cv2.circle(a, (cx, cy), r, c, -1, L8), tuple(v * 3 // 4 for v in c1))
        cv2.circle(img, (cx - r // 6, cy - r // 6), int(r * 0.8), c1, -1, L8)
        for sx, a0 in ((cx + r, 90), (cx - r, 270)):  # two seams, as on a tennis ball
            cv2.ellipse(img, (sx, cy), (int(r * .6), int(r * 1.1)), 0, a0, a0 + 180, c2, max(1, r // 5), L8)
        cv2.circle(img, (cx - int(r * 0.4), cy - int(r * 0.4)), max(1, r // 5), (245, 245, 245), -1, L8)
    elif kind == "creature":  # two colours: a striped body and a head, two eyes with pupils
        both(lambda a, c: cv2.ellipse(a, (cx, int(s * .64)), (int(s * .45), int(s * .33)), 0, 0, 360, c, -1, L8), c1)
        for k in range(3):  # bands of the head's colour across the body
            yb = int(s * (.5 + .14 * k))
            cv2.rectangle(img, (0, yb), (w - 1, yb + max(1, int(s * .06))), c2, -1, L8)
        both(lambda a, c: cv2.ellipse(a, (cx, int(s * .3)), (int(s * .3), int(s * .25)), 0, 0, 360, c, -1, L8), c2)
        for fx in (cx - int(s * .25), cx + int(s * .25)):  # feet
            both(lambda a, c: cv2.ellipse(a, (fx, int(s * .93)), (int(s * .12), max(1, int(s * .06))), 0, 0, 360, c, -1, L8), c2)
        cv2.line(img, (cx - int(s * .08), int(s * .42)), (cx + int(s * .08), int(s * .42)), (10, 10, 10), 1, L8)  # mouth
        er = max(2, int(s * .09))
        for ex in (cx - int(s * .12), cx + int(s * .12)):
            cv2.circle(img, (ex, int(s * .28)), er, (250, 250, 250), -1, L8)
            cv2.circle(img, (ex, int(s * .28)), max(1, er // 2), (10, 10, 10), -1, L8)
    elif kind == "pole":  # banded post with a crossbar near the top
        band = int(rng.integers(4, 11))
        for y0 in range(0, h, band):
            col = c1 if (y0 // band) % 2 == 0 else c2
            both(lambda a, c: cv2.rectangle(a, (cx - pw // 2, y0), (cx - pw // 2 + pw - 1, y0 + band - 1), c, -1, L8), col)
        by = int(h * rng.uniform(0.1, 0.25))
        both(lambda a, c: cv2.rectangle(a, (0, by), (w - 1, by + bar_t - 1), c, -1, L8), c2)
    elif kind == "flower":  # petals of alternating shades, each with a dark midrib, around a seeded centre
        n = int(rng.integers(5, 9))
        for i in range(n):
            ang = 2 * np.pi * i / n
            px, py = cx + int(r * .5 * np.cos(ang)), cy + int(r * .5 * np.sin(ang))
            both(lambda a, c: cv2.ellipse(a, (px, py), (max(2, int(r * .5)), max(1, int(r * .22))),
                                          np.degrees(ang), 0, 360, c, -1, L8), c1 if i % 2 else tuple(v * 3 // 5 for v in c1))
        for i in range(n):
            ang = 2 * np.pi * i / n
            cv2.line(img, (cx, cy), (cx + int(r * .85 * np.cos(ang)), cy + int(r * .85 * np.sin(ang))),
                     tuple(v // 2 for v in c1), max(1, r // 10), L8)
        both(lambda a, c: cv2.circle(a, (cx, cy), max(2, int(r * .22)), c, -1, L8), c2)
        for _ in range(5):
            a, rad = rng.uniform(0, 2 * np.pi), rng.uniform(0, r * .22)
            cv2.circle(img, (cx + int(rad * np.cos(a)), cy + int(rad * np.sin(a))), max(1, r // 12), (20, 20, 20), -1, L8)
    elif kind == "leaf":  # lens-shaped blade, midrib, side veins and a stalk, at a random angle
        ang, t = rng.uniform(0, np.pi), np.linspace(0, 1, 24)
        u = (t - 0.5) * s * 0.8
        v = np.sin(np.pi * t) * s * rng.uniform(0.15, 0.25)
        d, e = np.array([np.cos(ang), np.sin(ang)]), np.array([-np.sin(ang), np.cos(ang)])
        to_xy = lambda uu, vv: (np.array([cx, cy]) + np.outer(uu, d) + np.outer(vv, e)).round().astype(np.int32)
        poly = np.vstack([to_xy(u, v), to_xy(u[::-1], -v[::-1])])
        both(lambda a, c: cv2.fillPoly(a, [poly], c, L8), c1)
        base, tip = to_xy([-0.4 * s], [0])[0], to_xy([0.4 * s], [0])[0]
        cv2.line(img, tuple(map(int, base)), tuple(map(int, tip)), c2, 1, L8)
        for f in (-0.2, 0.0, 0.2):
            for sgn in (-1, 1):  # side veins stay inside the blade; the mask clips them anyway
                p0, p1 = to_xy([f * s], [0])[0], to_xy([(f + 0.1) * s], [sgn * 0.1 * s])[0]
                cv2.line(img, tuple(map(int, p0)), tuple(map(int, p1)), c2, 1, L8)
        stalk = to_xy([-0.5 * s], [0])[0]
        both(lambda a, c: cv2.line(a, tuple(map(int, base)), tuple(map(int, stalk)), c, 1, L8), c2)
    elif kind == "ladybug":  # round shell with a dark head, midline and spots
        both(lambda a, c: cv2.circle(a, (cx, int(s * .56)), int(s * .42), c, -1, L8), c1)
        both(lambda a, c: cv2.ellipse(a, (cx, int(s * .2)), (int(s * .16), int(s * .1)), 0, 0, 360, c, -1, L8), dark)
        for ex in (cx - int(s * .1), cx + int(s * .1)):  # pale marks on the head
            cv2.circle(img, (ex, int(s * .18)), max(1, int(s * .04)), (235, 235, 235), -1, L8)
        cv2.line(img, (cx, int(s * .2)), (cx, int(s * .97)), dark, 1, L8)
        for _ in range(int(rng.integers(6, 11))):
            a, rad = rng.uniform(0, 2 * np.pi), rng.uniform(0.1, 0.32) * s
            cv2.circle(img, (cx + int(rad * np.cos(a)), int(s * .56 + rad * np.sin(a))), max(1, int(s * .07)), dark, -1, L8)
    x, y, bw, bh = cv2.boundingRect(mask)
    return img[y:y + bh, x:x + bw].copy(), mask[y:y + bh, x:x + bw].copy()


def paste(bg, patch, pmask, x, y):
    out = bg.copy()
    h, w = pmask.shape
    region = out[y:y + h, x:x + w]
    region[pmask > 0] = patch[pmask > 0]
    return out


def make_case(bg, kind, rng):
    """Places one object of `kind` in `bg` at a random spot >= BORDER px inside every edge."""
    H, W = bg.shape[:2]
    s = max(12, int(round(min(H, W) * rng.uniform(0.06, 0.14))))
    cx, cy = int(rng.integers(0, W)), int(rng.integers(0, H))
    local = bg[max(0, cy - s):cy + s, max(0, cx - s):cx + s].reshape(-1, 3).mean(0)  # colours avoid this
    patch, pmask = draw_object(kind, rng, s, H, local)
    h, w = pmask.shape
    x = int(np.clip(cx - w // 2, BORDER, W - w - BORDER))
    y = int(np.clip(cy - h // 2, BORDER, H - h - BORDER))
    mask = np.zeros((H, W), np.uint8)
    mask[y:y + h, x:x + w] = pmask
    return dict(src=paste(bg, patch, pmask, x, y), mask=mask, patch=patch, pmask=pmask, box=(x, y, w, h))


# ---------------------------------------------------------------- backgrounds

def smooth_noise(rng, h, w, cells):
    return cv2.resize(rng.random((cells + 1, cells + 1)).astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC)


def procedural(name, rng):
    grain = lambda h, w, sd: rng.normal(0, sd, (h, w, 3))
    if name == "proc_stripes":  # stripes bent by smooth noise, contrast modulated
        h, w = 375, 500
        yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
        a = rng.uniform(0, np.pi)
        u = xx * np.cos(a) + yy * np.sin(a) + 40 * smooth_noise(rng, h, w, 6)
        t = (0.5 + 0.5 * np.sin(2 * np.pi * u / rng.uniform(10, 24))) * (0.6 + 0.4 * smooth_noise(rng, h, w, 12))
        c1, c2 = rng.uniform(30, 225, (2, 3))
        img = c1 * (1 - t[..., None]) + c2 * t[..., None] + grain(h, w, 6)
    elif name == "proc_dots":  # many small random dots on a plain ground
        h, w = 400, 500
        img = np.full((h, w, 3), rng.uniform(40, 215, 3)) + grain(h, w, 5)
        for _ in range(1200):
            col = tuple(float(v) for v in rng.uniform(0, 255, 3))
            cv2.circle(img, (int(rng.integers(0, w)), int(rng.integers(0, h))), int(rng.integers(1, 6)), col, -1, cv2.LINE_8)
    elif name == "proc_bricks":  # running bond with jittered brick colours and mortar
        h, w = 500, 500
        img = np.full((h, w, 3), rng.uniform(150, 220, 3))
        bh = int(rng.integers(18, 28)); bw = 2 * bh + int(rng.integers(0, 10))
        base = rng.uniform(60, 180, 3)
        for row, y in enumerate(range(0, h, bh)):
            for x in range(-(row % 2) * bw // 2, w, bw):
                col = tuple(float(v) for v in np.clip(base + rng.normal(0, 18, 3), 0, 255))
                cv2.rectangle(img, (x + 2, y + 2), (x + bw - 3, y + bh - 3), col, -1, cv2.LINE_8)
        img += grain(h, w, 8)
    else:  # proc_clouds: smooth multi-octave noise, large smooth regions
        h, w = 333, 500
        t = sum(a * smooth_noise(rng, h, w, c) for c, a in ((3, .5), (8, .3), (24, .2)))
        c1, c2 = rng.uniform(20, 235, (2, 3))
        img = c1 * (1 - t[..., None]) + c2 * t[..., None] + grain(h, w, 2)
    return np.clip(img, 0, 255).astype(np.uint8)


PROCEDURAL = ("proc_stripes", "proc_dots", "proc_bricks", "proc_clouds")


def to_long_side(img):
    h, w = img.shape[:2]
    k = LONG_SIDE / max(h, w)
    return img if k == 1 else cv2.resize(img, (round(w * k), round(h * k)), interpolation=cv2.INTER_AREA if k < 1 else cv2.INTER_CUBIC)


def load_backgrounds(seed):
    """(name, image, split key, origin) for every background. A bundled sample that is the same
    picture as a shared photo takes that photo's split key, so one picture never sits in both halves."""
    out, thumbs = [], {}
    thumb = lambda im: cv2.resize(cv2.cvtColor(im, cv2.COLOR_BGR2GRAY), (32, 32), interpolation=cv2.INTER_AREA).astype(float)
    manifest = os.path.join(PHOTOS, "MANIFEST.tsv")
    if os.path.exists(manifest):
        with open(manifest, newline="") as f:
            for row in csv.DictReader(f, delimiter="\t"):
                im = cv2.imread(os.path.join(PHOTOS, "small", row["file"]), cv2.IMREAD_COLOR)
                if row["category"] in CATEGORIES and im is not None:
                    name = os.path.splitext(row["file"])[0]
                    out.append((name, to_long_side(im), name, "photo " + row["category"]))
                    thumbs[name] = thumb(out[-1][1])
    for path in sorted(glob.glob(os.path.join(ROOT, "resources", "samples", "*.png")) +
                       glob.glob(os.path.join(ROOT, "resources", "samples", "*.jpg"))):
        im, name = to_long_side(cv2.imread(path, cv2.IMREAD_COLOR)), "sample_" + os.path.splitext(os.path.basename(path))[0]
        same = [k for k, t in thumbs.items() if t.shape == thumb(im).shape and np.abs(t - thumb(im)).mean() < 6]
        out.append((name, im, same[0] if same else name, "sample" + (" (same picture as %s)" % same[0] if same else "")))
    for name in PROCEDURAL:
        out.append((name, procedural(name, np.random.default_rng([seed, zlib.crc32(name.encode())])), name, "procedural"))
    return out


def split_halves(keys):
    """Background key -> "dev" or "held-out": keys ordered by a fixed hash, the first half is dev.
    Ranking (rather than hash parity) keeps the two halves the same size."""
    ranked = sorted(set(keys), key=lambda k: hashlib.sha256(k.encode()).hexdigest())
    return {k: "dev" if i < (len(ranked) + 1) // 2 else "held-out" for i, k in enumerate(ranked)}


def build_cases(seed, per_bg=3):
    """Three objects of different kinds per background, ordered round-robin (backgrounds in hash
    order within a round) so that --cases N keeps a spread of backgrounds and both halves."""
    rounds = [[] for _ in range(per_bg)]
    backgrounds = load_backgrounds(seed)
    split = split_halves(k for _, _, k, _ in backgrounds)
    for name, bg, key, _ in backgrounds:
        rng = np.random.default_rng([seed, zlib.crc32(name.encode())])
        for i, kind in enumerate(rng.choice(KINDS, per_bg, replace=False)):
            c = make_case(bg, str(kind), rng)
            c.update(name="%s_%d_%s" % (name, i, kind), background=name, kind=str(kind), split=split[key])
            rounds[i].append(c)
    order = lambda c: hashlib.sha256(("order " + c["background"]).encode()).hexdigest()  # not the split hash
    return [c for r in rounds for c in sorted(r, key=order)], [(n, o, split[k]) for n, _, k, o in backgrounds]


# ---------------------------------------------------------------- scoring

def best_ncc(image, patch, pmask):
    """Best zero-mean masked NCC of the object (patch, pmask) over image, at source scale. Only
    positions where the whole object lies inside the image count: an object cut by the border is
    not intact. OpenCV gives NaN where the image window is flat; that is no match."""
    h, w = pmask.shape
    if image.shape[0] < h or image.shape[1] < w:
        return 0.0, None
    r = cv2.matchTemplate(image.astype(np.float32), patch.astype(np.float32), cv2.TM_CCOEFF_NORMED,
                          mask=(pmask > 0).astype(np.float32))
    r = np.clip(np.nan_to_num(r, nan=0.0, posinf=0.0, neginf=0.0), -1.0, 1.0)
    y, x = np.unravel_index(int(np.argmax(r)), r.shape)
    return float(r[y, x]), (int(x), int(y))


def direct_ncc(image, patch, pmask):
    """The same score written out (per-channel means over the mask), for the self-test."""
    (h, w), m = pmask.shape, pmask > 0
    t = patch[m] - patch[m].mean(0)
    wins = [image[y:y + h, x:x + w][m].astype(float) for y in range(image.shape[0] - h + 1) for x in range(image.shape[1] - w + 1)]
    return max(((t * (q - q.mean(0))).sum() / math.sqrt((t * t).sum() * ((q - q.mean(0)) ** 2).sum()) for q in wins))


def self_test(seed):
    rng = np.random.default_rng(seed)
    bgs = [procedural(n, np.random.default_rng([seed, i])) for i, n in enumerate(PROCEDURAL)]
    img, obj = rng.integers(0, 256, (30, 36, 3)).astype(np.uint8), rng.integers(0, 256, (7, 9, 3)).astype(np.uint8)
    om = (rng.random((7, 9)) > 0.4).astype(np.uint8) * 255
    d = abs(best_ncc(img, obj, om)[0] - direct_ncc(img, obj.astype(float), om))
    too_big = best_ncc(img[:5], obj, om)[0]
    print("scorer vs direct computation: |diff| = %.2g; object larger than the image: %g" % (d, too_big))
    ok = d < 1e-4 and too_big == 0
    print("%-9s %8s %8s %9s %9s" % ("kind", "source", "moved", "60% wide", "erased"))
    for k, kind in enumerate(KINDS):
        worst = [1.0, 1.0, 0.0, 0.0]
        for trial in range(4):
            bg, other = bgs[(k + trial) % 4], bgs[(k + trial + 1) % 4]
            c = make_case(bg, kind, rng)
            p, m, (x, y, w, h) = c["patch"], c["pmask"], c["box"]
            H2, W2 = other.shape[:2]
            moved = paste(other, p, m, int(rng.integers(BORDER, W2 - w - BORDER + 1)),
                          int(rng.integers(BORDER, H2 - h - BORDER + 1)))
            nw = max(1, round(0.6 * w))
            narrow = paste(bg, cv2.resize(p, (nw, h), interpolation=cv2.INTER_AREA),
                           cv2.resize(m, (nw, h), interpolation=cv2.INTER_NEAREST), x + (w - nw) // 2, y)
            s = [best_ncc(im, p, m)[0] for im in (c["src"], moved, narrow, bg)]
            worst = [min(worst[0], s[0]), min(worst[1], s[1]), max(worst[2], s[2]), max(worst[3], s[3])]
        good = worst[0] >= 0.99 and worst[1] >= 0.99 and worst[2] < 0.8 and worst[3] < 0.5
        ok &= good
        print("%-9s %8.3f %8.3f %9.3f %9.3f  %s" % (kind, *worst, "ok" if good else "FAIL"))
    print("limits: source, moved >= 0.99; 60%% wide < 0.8 (kept needs %.2f); erased < 0.5" % KEEP)
    print("self-test", "passed" if ok else "FAILED")
    return 0 if ok else 1


# ---------------------------------------------------------------- running the methods

def run_command(cmd, out):
    """Runs one resize; returns (status, seconds, image or None). Never raises."""
    t0 = time.monotonic()
    try:
        p = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=TIMEOUT)
    except (subprocess.TimeoutExpired, OSError) as e:
        why = "timeout %d s" % TIMEOUT if isinstance(e, subprocess.TimeoutExpired) else e.strerror
        return "failed (%s)" % why, time.monotonic() - t0, None
    dt = time.monotonic() - t0
    if p.returncode != 0:
        tail = (p.stderr.strip().splitlines() or [""])[-1][:120]
        return "failed (exit %d: %s)" % (p.returncode, tail), dt, None
    img = cv2.imread(out, cv2.IMREAD_COLOR)
    return ("ok", dt, img) if img is not None else ("failed (no readable output)", dt, None)


def target_width(width_arg, src_w):  # as retarget resolves it: round half away from zero
    m = re.fullmatch(r"([0-9]+(?:\.[0-9]+)?)(%?)", width_arg)
    return int(math.floor(src_w * float(m[1]) / 100 + 0.5)) if m[2] else int(m[1])


def run_case(case, args):
    d = os.path.join(args.work, "cases", case["name"])
    os.makedirs(d, exist_ok=True)
    src = os.path.join(d, "src.png")
    cv2.imwrite(src, case["src"])
    cv2.imwrite(os.path.join(d, "mask.png"), case["mask"])
    size, rows = None, []
    # liblqr runs last so that it can be given the exact size retarget produced for this case
    for m in sorted(args.methods, key=lambda m: m == "lqr"):
        out = os.path.join(d, m + ".png")
        if m == "lqr":
            if size is None:
                size = (target_width(args.width, case["src"].shape[1]), case["src"].shape[0])
            cmd = [CONVERT, src, "-liquid-rescale", "%dx%d!" % size, out]
        else:
            cmd = [args.retarget, src, "-o", out, "--width", args.width, "--method", m, "--quiet", "--overwrite"]
        if os.path.exists(out):  # a stale result from an earlier run must not count
            os.remove(out)
        status, dt, img = run_command(cmd, out)
        ncc, loc = best_ncc(img, case["patch"], case["pmask"]) if img is not None else (None, None)
        if img is not None and size is None and m != "lqr":
            size = (img.shape[1], img.shape[0])
        rows.append(dict(case=case["name"], split=case["split"], background=case["background"], kind=case["kind"],
                         method=m, ncc=ncc, loc=loc, status=status, seconds=dt,
                         shape=None if img is None else img.shape[:2]))
    return rows


# ---------------------------------------------------------------- report

def pct(rows):
    done = [r for r in rows if r["ncc"] is not None]
    return "%5.1f%%" % (100.0 * sum(r["ncc"] >= KEEP for r in done) / len(done)) if done else "  n/a "


def print_tables(rows, methods):
    halves = ("dev", "held-out")
    print("\nkept = masked NCC >= %.2f at source scale; %% of completed runs (failed runs counted apart)" % KEEP)
    print("%-10s %8s %9s %8s   %-24s %6s" % ("method", "dev", "held-out", "all", "median NCC dev/held/all", "failed"))
    for m in methods:
        rm = [r for r in rows if r["method"] == m]
        med = lambda rr: "%.3f" % statistics.median([r["ncc"] for r in rr if r["ncc"] is not None]) \
            if any(r["ncc"] is not None for r in rr) else "n/a"
        by = [[r for r in rm if r["split"] == h] for h in halves] + [rm]
        print("%-10s %8s %9s %8s   %-24s %6d" % (m, *(pct(b) for b in by), "/".join(med(b) for b in by),
                                                 sum(r["ncc"] is None for r in rm)))
    print("\nkept per object kind: all (dev|held-out)")
    print("%-9s %3s " % ("kind", "n") + "".join("%-22s" % m for m in methods))
    for k in (k for k in KINDS if any(r["kind"] == k for r in rows)):
        rk = [r for r in rows if r["kind"] == k]
        cell = lambda rr: "%s (%s|%s)" % (pct(rr).strip(), *(pct([r for r in rr if r["split"] == h]).strip() for h in halves))
        print("%-9s %3d " % (k, len({r["case"] for r in rk})) + "".join("%-22s" % cell([r for r in rk if r["method"] == m]) for m in methods))


def fit_tile(img, size=200):
    h, w = img.shape[:2]
    k = min(size / w, size / h)
    im = cv2.resize(img, (max(1, round(w * k)), max(1, round(h * k))),
                    interpolation=cv2.INTER_NEAREST if k >= 1 else cv2.INTER_AREA)
    tile = np.full((size, size, 3), 40, np.uint8)
    y, x = (size - im.shape[0]) // 2, (size - im.shape[1]) // 2
    tile[y:y + im.shape[0], x:x + im.shape[1]] = im
    return tile


def crop_at(img, cx, cy, w, h):  # grey where the window leaves the image
    big = cv2.copyMakeBorder(img, h, h, w, w, cv2.BORDER_CONSTANT, value=(40, 40, 40))
    x0, y0 = int(np.clip(round(cx - w / 2), -w, img.shape[1])) + w, int(np.clip(round(cy - h / 2), -h, img.shape[0])) + h
    return big[y0:y0 + h, x0:x0 + w]


def locate(res, src, box, ncc, loc, window):
    """Where to look in the result: at the object's best match when it was found at all, else
    where its surroundings went (masked NCC of the window minus the object), else at the
    position scaled by the width ratio. Returns (centre x, centre y, how)."""
    x, y, w, h = box
    if ncc >= 0.5:
        return loc[0] + w / 2, loc[1] + h / 2, "match"
    cw, ch = window
    x0, y0 = max(0, int(x + w / 2 - cw / 2)), max(0, int(y + h / 2 - ch / 2))
    x1, y1 = min(src.shape[1], x0 + cw), min(src.shape[0], y0 + ch)
    ring = np.ones((y1 - y0, x1 - x0), np.uint8)
    ring[y - y0:y - y0 + h, x - x0:x - x0 + w] = 0
    score, at = best_ncc(res, src[y0:y1, x0:x1], ring)
    if score >= 0.6:
        return at[0] + x + w / 2 - x0, at[1] + y + h / 2 - y0, "context"
    return (x + w / 2) * res.shape[1] / src.shape[1], y + h / 2, "scaled"


def contact_sheet(rows, cases, method, work, n=12, cols=6, size=200):
    """Worst n cases: source crop around the object above, the same window size of the result
    below (placed by locate)."""
    done = sorted((r for r in rows if r["method"] == method and r["ncc"] is not None), key=lambda r: r["ncc"])[:n]
    if not done:
        return None
    tiles = []
    for r in done:
        c = cases[r["case"]]
        x, y, w, h = c["box"]
        mg = max(12, min(w, h) // 2)
        cw, ch = w + 2 * mg, h + 2 * mg
        res = cv2.imread(os.path.join(work, "cases", r["case"], method + ".png"), cv2.IMREAD_COLOR)
        src = c["src"]
        cx, cy, how = locate(res, src, c["box"], r["ncc"], r["loc"], (cw, ch))
        top = fit_tile(crop_at(src, x + w / 2, y + h / 2, cw, ch), size)
        bot = fit_tile(crop_at(res, cx, cy, cw, ch), size)
        label = np.full((34, size, 3), 255, np.uint8)
        cv2.putText(label, "%s ncc %.2f @%s" % (r["kind"], r["ncc"], how), (3, 13), cv2.FONT_HERSHEY_SIMPLEX, 0.42, 0, 1)
        cv2.putText(label, r["background"][:28], (3, 28), cv2.FONT_HERSHEY_SIMPLEX, 0.38, 0, 1)
        tiles.append(cv2.copyMakeBorder(np.vstack([top, bot, label]), 2, 2, 2, 2, cv2.BORDER_CONSTANT, value=(255, 255, 255)))
    while len(tiles) % cols:
        tiles.append(np.full_like(tiles[0], 255))
    sheet = np.vstack([np.hstack(tiles[i:i + cols]) for i in range(0, len(tiles), cols)])
    path = os.path.join(work, "worst_%s.png" % method)
    cv2.imwrite(path, sheet)
    return path


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__.split("\n\n", 2)[2])
    ap.add_argument("--self-test", action="store_true", help="check the scorer on known cases and exit")
    ap.add_argument("--seed", type=int, default=1, help="seed for objects, placements and procedural textures (1)")
    ap.add_argument("--work", default="/tmp/objpres", help="directory for cases, results and sheets (/tmp/objpres)")
    ap.add_argument("--methods", default=METHODS, help="comma-separated; lqr is ImageMagick's -liquid-rescale (%s)" % METHODS)
    ap.add_argument("--width", default="50%", help="target width, pixels or percent of the source (50%%)")
    ap.add_argument("--cases", type=int, default=0, help="use at most N cases (all)")
    ap.add_argument("--jobs", type=int, default=1, help="cases run in parallel (1)")
    ap.add_argument("--retarget", default=os.path.join(ROOT, "build", "core", "cli", "retarget"), help="retarget binary")
    ap.add_argument("--out", help="results CSV (WORK/object_preservation.csv)")
    args = ap.parse_args()
    if args.self_test:
        return self_test(args.seed)
    if not re.fullmatch(r"[0-9]+(\.[0-9]+)?%?", args.width):
        ap.error("--width %r: give pixels (640) or a percentage (50%%)" % args.width)
    args.methods = [m for m in args.methods.split(",") if m]
    args.retarget = os.path.abspath(args.retarget)
    if any(m != "lqr" for m in args.methods) and not os.access(args.retarget, os.X_OK):
        return print("object_preservation.py: retarget not found at %s (build it or pass --retarget)" % args.retarget,
                     file=sys.stderr) or 2
    if "lqr" in args.methods and not os.access(CONVERT, os.X_OK):
        return print("object_preservation.py: %s not found (needed for lqr)" % CONVERT, file=sys.stderr) or 2
    args.out = args.out or os.path.join(args.work, "object_preservation.csv")
    os.makedirs(args.work, exist_ok=True)

    t0 = time.monotonic()
    cases, backgrounds = build_cases(args.seed)
    cases = cases[:args.cases] if args.cases > 0 else cases
    for h in ("dev", "held-out"):
        names = ["%s [%s]" % (n, o) for n, o, sp in backgrounds if sp == h]
        print("backgrounds %s (%d): %s" % (h, len(names), "; ".join(names)))
    print("%d cases x %d methods, width %s, %d jobs" % (len(cases), len(args.methods), args.width, args.jobs))
    rows = []
    with ThreadPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for i, rr in enumerate(pool.map(lambda c: run_case(c, args), cases)):
            rows += rr
            print("[%d/%d] %-40s %s" % (i + 1, len(cases), rr[0]["case"], " ".join(
                "%s=%s" % (r["method"], "%.2f" % r["ncc"] if r["ncc"] is not None else "FAILED") for r in rr)), flush=True)
    for r in (r for r in rows if r["ncc"] is None):
        print("failed: %s %s: %s" % (r["case"], r["method"], r["status"]))
    os.makedirs(os.path.dirname(os.path.abspath(args.out)), exist_ok=True)
    with open(args.out, "w", newline="") as f:
        wr = csv.writer(f)
        wr.writerow(["case", "split", "background", "kind", "method", "ncc", "kept", "status", "seconds", "out_w", "out_h"])
        for r in rows:
            done = r["ncc"] is not None
            wr.writerow([r[k] for k in ("case", "split", "background", "kind", "method")] +
                        ["%.4f" % r["ncc"] if done else "", int(r["ncc"] >= KEEP) if done else "failed", r["status"],
                         "%.2f" % r["seconds"], *(r["shape"][::-1] if r["shape"] else ("", ""))])
    print_tables(rows, args.methods)
    by_name = {c["name"]: c for c in cases}
    sheets = [contact_sheet(rows, by_name, m, args.work) for m in args.methods]
    print("\nresults: %s\nsheets: %s" % (args.out, " ".join(s for s in sheets if s)))
    print("done in %.0f s" % (time.monotonic() - t0))
    return 0


if __name__ == "__main__":
    sys.exit(main())
