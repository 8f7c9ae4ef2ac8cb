#!/usr/bin/python3
"""Benchmark of the T-mask (texture region) detector on hard synthetic composites.

Each case is a HOST without texture (sky with soft clouds, calm water, bokeh, a studio gradient,
large flat shaded polygons) with one or two TEXTURE regions of random blob shape (a union of
ellipses, or thresholded smooth noise) pasted in under an exact ground-truth mask. Textures are
crops of the pure-texture shared photos at 0.5x-2x, or procedural ones with large texels: tiles and
bricks, rows of cups, wave/facade bands, leaves seen close, big pebbles. About half of the cases
hold a solid disc or sign inside a texture region, which is not texture in the truth. Hosts and
procedural textures come grey and in colour; long side 500 px, aspect 4:3, 3:2 or 16:9, landscape
or portrait. Everything follows from --seed.

Each case goes through `retarget analyze`; its tmask.png is scored against the truth: IoU,
precision and recall of texture (T = 255), obj->T, the share of an embedded object marked as
texture, and T->obj, the share of the true texture in the analyzer's objects.png (salient objects,
which the pipeline takes out of the T-mask) where it writes one. The k-th case of a texture
family goes to the "tune" or "held-out" half by the parity of k + hash(family, seed), so each
family is in both halves (host families too from 36 cases on).

Usage:
  tests/bench/tmask_composites.py [--cases 40] [--seed 1] [--jobs 2] [--work /tmp/tmaskcomp]
  tests/bench/tmask_composites.py --real DIR [--masks MASKDIR] [--work DIR2]
      # the photos of DIR against MASKDIR/NAME.mask.png (255 = texture; MASKDIR defaults to DIR)

Writes into WORK: cases/ (composites and NAME.truth.png), dump/NAME/ (the analyzer's maps),
results.csv and worst.png: the 10 worst cases as composite | truth (white = texture, grey =
embedded object) | detected (white = hit, red = false texture, blue = missed texture).
Exit status: 0, 1 when an analysis failed, 2 on a usage error.
"""
import argparse, colorsys, csv, functools, hashlib, re, shutil, subprocess, sys, time  # noqa: E401
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import cv2
import numpy as np

ROOT = Path(__file__).resolve().parents[2]
PHOTOS = ROOT.parent / "shared" / "data" / "photos"
ASPECTS = (4 / 3, 3 / 2, 16 / 9)

# ---- small image helpers (float32 RGB in [0, 1]) ------------------------------------------------

def hsv(h, s, v):
    return np.array(colorsys.hsv_to_rgb(h % 1.0, s, v), np.float32)

def to_grey(img):
    return np.repeat((img @ np.array([.299, .587, .114], np.float32))[..., None], 3, axis=2)

def normalize(a):
    return (a - a.min()) / max(float(a.max() - a.min()), 1e-6)

def smooth_noise(rng, h, w, cy, cx=None, blur=0.0):
    """Noise in [0, 1] with features of about cy x cx px (a random grid, bicubically upsampled)."""
    cx = cx or cy
    grid = rng.random((int(h / cy) + 3, int(w / cx) + 3)).astype(np.float32)
    n = cv2.resize(grid, (w, h), interpolation=cv2.INTER_CUBIC)
    if blur:
        n = cv2.GaussianBlur(n, (0, 0), blur * cx / cy, blur)
    return normalize(n)

def ramp(h, w, angle):
    """0..1 along the direction `angle` (degrees)."""
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    a = np.deg2rad(angle)
    return normalize(xx * np.cos(a) + yy * np.sin(a))

def blend(c0, c1, t):
    return c0 * (1 - t[..., None]) + c1 * t[..., None]

def blit(img, rgb, alpha, cx, cy):
    """Alpha-blends a sprite centred at (cx, cy) into img, clipped at the borders."""
    sh, sw = alpha.shape
    x0, y0 = int(round(cx)) - sw // 2, int(round(cy)) - sh // 2
    bx0, by0 = max(0, x0), max(0, y0)
    bx1, by1 = min(img.shape[1], x0 + sw), min(img.shape[0], y0 + sh)
    if bx1 <= bx0 or by1 <= by0:
        return
    sl = (slice(by0 - y0, by1 - y0), slice(bx0 - x0, bx1 - x0))
    a = alpha[sl][..., None]
    img[by0:by1, bx0:bx1] = img[by0:by1, bx0:bx1] * (1 - a) + rgb[sl] * a

def rotated(draw, h, w, angle):
    """draw(H, W) on a canvas covering the frame at any angle, rotated and cropped to h x w."""
    d = int(np.ceil(np.hypot(h, w))) + 2
    M = cv2.getRotationMatrix2D((d / 2, d / 2), angle, 1.0)
    M[:, 2] += ((w - d) / 2, (h - d) / 2)
    return cv2.warpAffine(draw(d, d).astype(np.float32), M, (w, h), flags=cv2.INTER_LINEAR)

# ---- hosts: content without texture ---------------------------------------------------------------

def host_sky(rng, h, w):
    img = blend(hsv(rng.uniform(.55, .64), rng.uniform(.35, .75), rng.uniform(.55, .85)),
                hsv(rng.uniform(.5, .62), rng.uniform(.05, .3), rng.uniform(.85, 1)),
                ramp(h, w, 90 + rng.uniform(-10, 10)))
    # Clouds: low-frequency noise, strongly blurred, with soft edges and faint inner shading.
    n = smooth_noise(rng, h, w, rng.uniform(60, 150), blur=rng.uniform(8, 20))
    cover = np.clip((n - rng.uniform(.4, .6)) / rng.uniform(.15, .35), 0, 1) * rng.uniform(.6, .95)
    return blend(img, np.ones(3, np.float32) * (rng.uniform(.85, 1) - .2 * n[..., None]), cover)

def host_water(rng, h, w):
    hue = rng.uniform(.45, .62)
    img = blend(hsv(hue, rng.uniform(.3, .7), rng.uniform(.25, .5)),
                hsv(hue + rng.uniform(-.05, .05), rng.uniform(.2, .6), rng.uniform(.55, .85)), ramp(h, w, 90))
    streaks = smooth_noise(rng, h, w, rng.uniform(4, 12), rng.uniform(80, 250), blur=1.5)
    return img + ((streaks - .5) * rng.uniform(.05, .15))[..., None]

def host_bokeh(rng, h, w):
    img = blend(hsv(rng.random(), rng.uniform(.2, .6), rng.uniform(.02, .12)),
                hsv(rng.random(), rng.uniform(.2, .6), rng.uniform(.1, .3)), ramp(h, w, rng.uniform(0, 360)))
    light, hue = np.zeros_like(img), rng.random()
    for _ in range(rng.integers(8, 26)):
        c = hsv(hue + rng.uniform(-.08, .08), rng.uniform(.2, .8), rng.uniform(.3, .9))
        cv2.circle(light, (int(rng.uniform(0, w)), int(rng.uniform(0, h))),
                   int(min(h, w) * rng.uniform(.04, .12)), tuple(map(float, c)), -1, cv2.LINE_AA)
    return img + cv2.GaussianBlur(light, (0, 0), rng.uniform(3, 10))

def host_studio(rng, h, w):
    hue = rng.random()
    img = blend(hsv(hue, rng.uniform(0, .4), rng.uniform(.3, .7)),
                hsv(hue + rng.uniform(-.1, .1), rng.uniform(0, .4), rng.uniform(.6, .95)),
                ramp(h, w, rng.uniform(0, 360)))
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    r = np.hypot(xx - rng.uniform(.3, .7) * w, yy - rng.uniform(.3, .7) * h) / np.hypot(w, h)
    return img * (1 - rng.uniform(.2, .6) * r ** 2)[..., None]  # vignette

def host_flat(rng, h, w):
    img, s = host_studio(rng, h, w), min(h, w)
    for _ in range(rng.integers(3, 6)):
        pts = rng.normal(0, s * rng.uniform(.1, .22), (8, 2)) + (rng.uniform(0, w), rng.uniform(0, h))
        m = np.zeros((h, w), np.uint8)
        cv2.fillConvexPoly(m, cv2.convexHull(pts.astype(np.int32)), 255, cv2.LINE_AA)
        shading = .8 + .4 * ramp(h, w, rng.uniform(0, 360))
        face = hsv(rng.random(), rng.uniform(.1, .8), rng.uniform(.2, .9)) * shading[..., None]
        img = blend(img, face, m / np.float32(255))
    return img

# ---- textures: each returns (image, detail) -------------------------------------------------------

@functools.lru_cache(maxsize=None)
def load_rgb(path):
    return cv2.cvtColor(cv2.imread(str(path), cv2.IMREAD_COLOR), cv2.COLOR_BGR2RGB).astype(np.float32) / 255

def texture_sources():
    """Manifest photos of category pure_texture whose description says the texture fills 100% of
    the frame (coins, brushes and the aerial town also show background or water)."""
    manifest = PHOTOS / "MANIFEST.tsv"
    if not manifest.is_file():
        return []
    with open(manifest, newline="") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    return [PHOTOS / "small" / r["file"] for r in rows if r["category"] == "pure_texture"
            and (m := re.search(r"(\d+)%", r["description"])) and int(m.group(1)) == 100]

def tex_photo(rng, h, w, sources):
    path = sources[rng.integers(len(sources))]
    s = float(np.exp(rng.uniform(np.log(.5), np.log(2))))
    img = cv2.resize(load_rgb(path), None, fx=s, fy=s,
                     interpolation=cv2.INTER_AREA if s < 1 else cv2.INTER_CUBIC)
    # A small scale leaves the photo smaller than the frame: mirror it out.
    pad = ((0, max(0, h - img.shape[0])), (0, max(0, w - img.shape[1])), (0, 0))
    img = np.pad(img, pad, mode="symmetric")
    y, x = rng.integers(0, img.shape[0] - h + 1), rng.integers(0, img.shape[1] - w + 1)
    return img[y:y + h, x:x + w], f"{path.stem}@{s:.2f}x"

def tex_tiles(rng, h, w):
    tw = int(rng.integers(30, 91))
    th = tw if rng.random() < .35 else int(rng.integers(max(16, tw // 3), tw))
    mortar, bond = int(rng.integers(2, 7)), rng.random() < .6
    base = hsv(rng.random(), rng.uniform(.15, .7), rng.uniform(.35, .8))
    mort = hsv(rng.random(), rng.uniform(0, .15), rng.uniform(.2, .9))
    def draw(H, W):
        img = np.empty((H, W, 3), np.float32)
        img[:] = mort
        ox = int(rng.integers(0, tw))
        for row, y in enumerate(range(0, H, th)):
            shift = ox + (tw // 2 if bond and row % 2 else 0)  # running bond
            for x in range(-shift, W, tw):
                c = base * rng.uniform(.85, 1.15, 3) * rng.uniform(.75, 1.2)  # per-tile jitter
                cv2.rectangle(img, (x + mortar, y + mortar), (x + tw - 1, y + th - 1),
                              tuple(map(float, c)), -1)
        return img * (1 + .12 * (smooth_noise(rng, H, W, 3) - .5))[..., None]
    angle = [0, 0, 90, rng.uniform(-25, 25)][rng.integers(4)]
    return rotated(draw, h, w, angle), f"tile {tw}x{th} mortar {mortar}"

def cup_sprite(r):
    """Value and alpha of a cup seen from above: a lit rim around a shaded bowl."""
    yy, xx = np.mgrid[-r - 1:r + 2, -r - 1:r + 2].astype(np.float32)
    d, ang = np.hypot(xx, yy) / r, np.arctan2(yy, xx)
    value = np.where(d > .78, .75 + .25 * np.cos(ang + 2.3), .35 + .35 * d + .15 * np.cos(ang - .8))
    return value, np.clip((1 - d) * r + .5, 0, 1)

def tex_cups(rng, h, w):
    r = int(rng.integers(14, 36))
    pitch, hexa = r * rng.uniform(2.1, 2.8), rng.random() < .5
    bg = hsv(rng.random(), rng.uniform(0, .5), rng.uniform(.2, .8))
    cup = hsv(rng.random(), rng.uniform(0, .7), rng.uniform(.6, 1))
    value, alpha = cup_sprite(r)
    def draw(H, W):
        img = np.empty((H, W, 3), np.float32)
        img[:] = bg
        for j, y in enumerate(np.arange(0, H + pitch, pitch)):
            for x in np.arange(-(pitch / 2 if hexa and j % 2 else 0), W + pitch, pitch):
                blit(img, value[..., None] * cup * rng.uniform(.85, 1.15, 3), alpha,
                     x + rng.normal(0, r * .06), y + rng.normal(0, r * .06))
        return img
    return rotated(draw, h, w, rng.uniform(-15, 15)), f"cup r {r} pitch {pitch:.0f}"

def tex_waves(rng, h, w):
    period, wl = rng.uniform(18, 60), rng.uniform(80, 300)
    amp, hard = rng.uniform(0, .6) * period, rng.uniform(1, 4)  # hard > 1: facade-like flat bands
    c0 = hsv(rng.random(), rng.uniform(0, .6), rng.uniform(.1, .5))
    c1 = hsv(rng.random(), rng.uniform(0, .6), rng.uniform(.5, .95))
    def draw(H, W):
        yy, xx = np.mgrid[0:H, 0:W].astype(np.float32)
        phase = 2 * np.pi * (yy + amp * np.sin(2 * np.pi * xx / wl + rng.uniform(0, 6.3))) / period
        t = .5 + .5 * np.tanh(hard * np.sin(phase)) / np.tanh(hard)
        t += .15 * (smooth_noise(rng, H, W, 4) - .5) + .08 * (smooth_noise(rng, H, W, 30) - .5)
        return blend(c0, c1, t)
    return rotated(draw, h, w, rng.uniform(0, 180)), f"period {period:.0f} hard {hard:.1f}"

def tex_leaves(rng, h, w):
    hue = rng.uniform(.2, .4) if rng.random() < .7 else rng.uniform(.02, .12)  # green or autumn
    size = rng.uniform(30, 70)
    img = np.empty((h, w, 3), np.float32)
    img[:] = hsv(hue, .6, .12)  # shadow between the leaves
    for _ in range(int(2.5 * h * w / (np.pi * size * size * .4))):
        a = size * rng.uniform(.7, 1.3)
        b, th, spacing = a * rng.uniform(.3, .55), rng.uniform(0, np.pi), a * rng.uniform(.25, .4)
        R = int(a) + 2
        yy, xx = np.mgrid[-R:R + 1, -R:R + 1].astype(np.float32)
        u = (xx * np.cos(th) + yy * np.sin(th)) / a
        v = (-xx * np.sin(th) + yy * np.cos(th)) / b
        d = np.hypot(u, v)
        # Midrib along the major axis, side veins slanting towards the tip.
        side = np.mod(u * a - np.abs(v) * b * 1.2, spacing)
        vein = (np.abs(v) * b < .9) | (((side < .8) | (side > spacing - .8)) & (d < .85))
        value = (.8 + .15 * u + .12 * np.sign(v)) * np.where(vein, 1.25, 1)
        col = hsv(hue + rng.uniform(-.04, .04), rng.uniform(.4, .85), rng.uniform(.3, .75))
        blit(img, value[..., None] * col, np.clip((1 - d) * b + .5, 0, 1),
             rng.uniform(-a, w + a), rng.uniform(-a, h + a))
    return img, f"leaf {size:.0f} px"

def tex_pebbles(rng, h, w):
    size = rng.uniform(12, 32)
    labels = np.zeros((h, w), np.int32)
    n = int(1.6 * h * w / (np.pi * size * size * .7))
    for i in range(1, n + 1):
        r = size * rng.uniform(.6, 1.4)
        cv2.ellipse(labels, (int(rng.uniform(0, w)), int(rng.uniform(0, h))),
                    (int(r), int(r * rng.uniform(.55, 1))), rng.uniform(0, 180), 0, 360, i, -1)
    # Each pebble is a dome over its own outline (distance to its edge), lit from the top left.
    lf, k = labels.astype(np.float32), np.ones((3, 3), np.uint8)
    inside = ((labels > 0) & (cv2.dilate(lf, k) == cv2.erode(lf, k))).astype(np.uint8)
    dist = cv2.distanceTransform(inside, cv2.DIST_L2, 3)
    peak = np.zeros(n + 1, np.float32)
    np.maximum.at(peak, labels.ravel(), dist.ravel())
    height = np.sqrt(np.clip(dist / np.maximum(peak[labels], 1), 0, 1)) * size * .5
    gy, gx = np.gradient(cv2.GaussianBlur(height, (0, 0), 1))
    lambert = np.clip((.5 * gx + .5 * gy + .7) / np.sqrt(gx * gx + gy * gy + 1), 0, 1)
    hue = rng.uniform(.04, .12)
    cols = np.array([hsv(hue + rng.uniform(-.03, .03), rng.uniform(.05, .35), rng.uniform(.35, .85))
                     for _ in range(n + 1)])
    img = cols[labels] * (.35 + .8 * lambert)[..., None]
    img[inside == 0] = hsv(hue, .3, rng.uniform(.08, .2))
    return img * (1 + .1 * (smooth_noise(rng, h, w, 2) - .5))[..., None], f"pebble {size:.0f} px"

HOSTS = {"sky": host_sky, "water": host_water, "bokeh": host_bokeh, "studio": host_studio, "flat": host_flat}
TEXTURES = {"photo": tex_photo, "tiles": tex_tiles, "cups": tex_cups, "waves": tex_waves,
            "leaves": tex_leaves, "pebbles": tex_pebbles}

# ---- composites -----------------------------------------------------------------------------------

def region(rng, h, w, frac, cx, cy):
    """A blob of about frac of the frame around (cx, cy)."""
    s = min(h, w)
    if rng.random() < .5:
        ells = [(rng.normal(0, .12 * s, 2), rng.uniform(.12, .3, 2) * s, rng.uniform(0, 180))
                for _ in range(rng.integers(2, 6))]
        def draw(k):  # ellipses spread and grown by k
            m = np.zeros((h, w), np.uint8)
            for off, ax, ang in ells:
                cv2.ellipse(m, (int(cx + k * off[0]), int(cy + k * off[1])),
                            (max(2, int(k * ax[0])), max(2, int(k * ax[1]))), ang, 0, 360, 255, -1)
            return m > 0
        return draw(np.sqrt(frac * h * w / max(1, np.count_nonzero(draw(1.0))))), "ellipses"
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    # Smooth noise under a Gaussian envelope: one blob with a wobbly outline.
    f = np.exp(-((xx - cx) ** 2 + (yy - cy) ** 2) / (2 * (.3 * s) ** 2))
    f *= .5 + smooth_noise(rng, h, w, s * rng.uniform(.15, .3))
    return f >= np.quantile(f, 1 - frac), "noise"

def embed_object(rng, img, truth):
    """Paints a solid disc or sign fully inside the texture and takes it out of the truth."""
    size = min(truth.shape) * rng.uniform(.08, .15)
    dist = cv2.distanceTransform(truth.astype(np.uint8), cv2.DIST_L2, 5)
    ys, xs = np.nonzero(dist > .75 * size + 4)  # room for the object and a rim of texture
    if not len(ys):
        return None, ""
    j = rng.integers(len(ys))
    c, m = (int(xs[j]), int(ys[j])), np.zeros(truth.shape, np.uint8)
    col = hsv(rng.random(), rng.uniform(.5, 1), rng.uniform(.5, 1)) if rng.random() < .8 else hsv(0, 0, .95)
    if rng.random() < .5:
        kind = "disc"
        cv2.circle(m, c, int(size / 2), 255, -1)
    else:
        kind, hw, hh = "sign", size / 2, size / 2 * rng.uniform(.5, .8)
        hw, hh = (hh, hw) if rng.random() < .3 else (hw, hh)  # some signs stand upright
        p0, p1 = (int(c[0] - hw), int(c[1] - hh)), (int(c[0] + hw), int(c[1] + hh))
        cv2.rectangle(m, p0, p1, 255, -1)
    obj = m > 0
    img[obj] = (col * (.85 + .3 * ramp(*truth.shape, 90))[..., None])[obj]
    if kind == "sign":
        cv2.rectangle(img, p0, p1, tuple(map(float, col * .4)), 2)
    truth &= ~obj
    return obj, kind

def make_case(i, tfam, hfam, seed, sources):
    rng = np.random.default_rng([seed, i])
    short = int(round(500 / ASPECTS[rng.integers(3)]))
    h, w = (short, 500) if rng.random() < .6 else (500, short)
    img = HOSTS[hfam](rng, h, w)
    grey_host, grey_tex = rng.random() < .3, tfam != "photo" and rng.random() < .35
    if grey_host:
        img = to_grey(img)
    truth, details, shapes, grey_src = np.zeros((h, w), bool), [], [], []
    nreg = 2 if rng.random() < .4 else 1
    for r in range(nreg):
        # Two regions sit in the two halves of the long side.
        along = rng.uniform(.35, .65) if nreg == 1 else (.28, .72)[r] + rng.uniform(-.05, .05)
        across = rng.uniform(.35, .65)
        cx, cy = (along * w, across * h) if w >= h else (across * w, along * h)
        m, shape = region(rng, h, w, rng.uniform(.2, .45) / nreg, cx, cy)
        m &= ~truth
        tex, detail = tex_photo(rng, h, w, sources) if tfam == "photo" else TEXTURES[tfam](rng, h, w)
        img[m] = (to_grey(tex) if grey_tex else tex)[m]
        grey_src.append(grey_tex or np.ptp(tex, axis=2).max() < 1e-3)  # grey photos count as grey
        truth |= m
        details.append(detail)
        shapes.append(shape)
    obj, kind = embed_object(rng, img, truth) if rng.random() < .5 else (None, "")
    img = img + rng.normal(0, rng.uniform(0, 1.5) / 255, img.shape)  # a little sensor noise
    grey = "+".join(n for n, g in (("host", grey_host), ("texture", all(grey_src))) if g)
    return dict(name=f"{i:03d}_{tfam}_in_{hfam}", texture=tfam, host=hfam, detail="; ".join(details),
                shape="+".join(shapes), grey=grey, size=f"{w}x{h}", object=kind, truth=truth, obj=obj,
                pixels=(np.clip(img, 0, 1) * 255 + .5).astype(np.uint8))

def half_of(family, k, seed):
    return ("tune", "held-out")[(k + hashlib.sha1(f"{family}:{seed}".encode()).digest()[0]) % 2]

def make_cases(n, seed, work):
    sources = texture_sources()
    tfams = [t for t in TEXTURES if t != "photo" or sources]
    if not sources:
        print(f"note: no pure textures in {PHOTOS}; the photo family is left out", file=sys.stderr)
    hfams, cases = list(HOSTS), []
    (work / "cases").mkdir(parents=True, exist_ok=True)
    for i in range(n):
        # Texture families cycle; the host shifts each round, so every pairing comes up.
        k = i // len(tfams)
        c = make_case(i, tfams[i % len(tfams)], hfams[(i + k) % len(hfams)], seed, sources)
        c["half"] = half_of(c["texture"], k, seed)
        c["image"] = work / "cases" / f"{c['name']}.png"
        cv2.imwrite(str(c["image"]), cv2.cvtColor(c.pop("pixels"), cv2.COLOR_RGB2BGR))
        cv2.imwrite(str(work / "cases" / f"{c['name']}.truth.png"), c["truth"].astype(np.uint8) * 255)
        cases.append(c)
    return cases

def real_cases(folder, masks):
    cases = []
    for p in sorted(Path(folder).iterdir()):
        if p.suffix.lower() not in (".png", ".jpg", ".jpeg") or p.name.endswith(".mask.png"):
            continue
        ref = Path(masks) / (p.stem + ".mask.png")
        mask = cv2.imread(str(ref), cv2.IMREAD_GRAYSCALE) if ref.is_file() else None
        if mask is None:
            if Path(masks) == Path(folder):
                print(f"note: {p.name} has no {p.stem}.mask.png; skipped", file=sys.stderr)
            continue
        cases.append(dict(name=p.stem, texture="real", host="real", detail="", shape="", grey="",
                          size=f"{mask.shape[1]}x{mask.shape[0]}", object="", truth=mask > 127, obj=None,
                          half="all", image=p))
    return cases

# ---- running and scoring --------------------------------------------------------------------------

def run_case(cli, case, work):
    dump = work / "dump" / case["name"]
    shutil.rmtree(dump, ignore_errors=True)
    dump.mkdir(parents=True)
    t0, det = time.monotonic(), None
    try:
        p = subprocess.run([str(cli), "analyze", str(case["image"]), "--dump-dir", str(dump), "--quiet"],
                           capture_output=True, text=True, timeout=120)
        det = cv2.imread(str(dump / "tmask.png"), cv2.IMREAD_GRAYSCALE) if p.returncode == 0 else None
        last = (p.stderr.strip().splitlines() or ["no message"])[-1]
        status = (f"exit {p.returncode}: {last}" if p.returncode else
                  "no tmask.png" if det is None else
                  "size mismatch" if det.shape != case["truth"].shape else "ok")
    except subprocess.TimeoutExpired:
        status = "timeout after 120 s"
    case.update(status=status, seconds=time.monotonic() - t0, det=None, iou=np.nan, precision=np.nan,
                recall=np.nan, det_frac=np.nan, obj_as_t=np.nan, t_as_obj=np.nan)
    if status == "ok":
        d, t = det > 127, case["truth"]
        tp, fp, fn = np.sum(d & t), np.sum(d & ~t), np.sum(~d & t)
        case.update(det=d, iou=tp / max(1, tp + fp + fn), precision=tp / max(1, tp + fp),
                    recall=tp / max(1, tp + fn), det_frac=d.mean())
        if case["obj"] is not None:
            case["obj_as_t"] = d[case["obj"]].mean()
        objects = cv2.imread(str(dump / "objects.png"), cv2.IMREAD_GRAYSCALE) \
            if (dump / "objects.png").is_file() else None
        if objects is not None and objects.shape == t.shape and t.any():
            case["t_as_obj"] = (objects > 127)[t].mean()
    shown = f"IoU {case['iou']:.3f}" if status == "ok" else status
    print(f"  {case['name']:<28} {shown}  {case['seconds']:.1f} s", flush=True)
    return case

def stats(rows):
    ok = [r for r in rows if r["status"] == "ok"]
    worst = min(ok, key=lambda r: r["iou"]) if ok else None
    objs = [r["obj_as_t"] for r in ok if r["obj"] is not None]
    t_obj = [r["t_as_obj"] for r in ok if not np.isnan(r["t_as_obj"])]
    mean = lambda key: np.mean([r[key] for r in ok]) if ok else np.nan
    return dict(n=len(rows), fail=len(rows) - len(ok), iou=mean("iou"), p=mean("precision"), r=mean("recall"),
                worst=f"{worst['iou']:.3f} ({worst['name']})" if worst else "-",
                obj=f"{np.mean(objs):.2f} ({len(objs)})" if objs else "-",
                t_obj=f"{np.mean(t_obj):.2f}" if t_obj else "-")

def table(title, groups, halves=False):
    wl = max(10, *(len(label) for label, _ in groups))
    print(f"\n{title}")
    extra = f" {'tune':>6} {'held':>6}" if halves else ""
    print(f"{'':<{wl}} {'n':>3} {'fail':>4} {'IoU':>6}{extra} {'worst IoU (case)':<38}"
          f" {'P':>6} {'R':>6} {'T->obj':>6}  obj->T (n)")
    for label, rows in groups:
        s = stats(rows)
        if halves:  # mean IoU of each half; "-" where a half has none of this family
            part = [stats([r for r in rows if r["half"] == h])["iou"] for h in ("tune", "held-out")]
            extra = "".join(f" {'-' if np.isnan(v) else f'{v:.3f}':>6}" for v in part)
        print(f"{label:<{wl}} {s['n']:>3} {s['fail']:>4} {s['iou']:>6.3f}{extra} {s['worst']:<38}"
              f" {s['p']:>6.3f} {s['r']:>6.3f} {s['t_obj']:>6}  {s['obj']}")

def write_csv(cases, path):
    keys = ["name", "half", "texture", "host", "detail", "shape", "grey", "size", "object", "status",
            "seconds", "iou", "precision", "recall", "det_frac", "truth_frac", "obj_as_t",
            "t_as_obj"]
    with open(path, "w", newline="") as f:
        out = csv.writer(f)
        out.writerow(keys)
        for c in cases:
            c["truth_frac"] = c["truth"].mean()
            out.writerow([f"{c[k]:.4f}" if isinstance(c[k], (float, np.floating)) else c[k] for k in keys])

def contact_sheet(cases, path, k=10, box=240):
    def fit(img):
        s = box / max(img.shape[:2])
        img = cv2.resize(img, (max(1, round(img.shape[1] * s)), max(1, round(img.shape[0] * s))),
                         interpolation=cv2.INTER_AREA)
        tile = np.full((box, box, 3), 64, np.uint8)
        y, x = (box - img.shape[0]) // 2, (box - img.shape[1]) // 2
        tile[y:y + img.shape[0], x:x + img.shape[1]] = img
        return tile
    rows = []
    for c in sorted(cases, key=lambda c: (c["status"] == "ok", c["iou"]))[:k]:
        t = c["truth"]
        truth = np.where(t, 255, 0).astype(np.uint8)
        if c["obj"] is not None:
            truth[c["obj"]] = 110
        det = np.zeros(t.shape + (3,), np.uint8)
        if c["det"] is not None:
            d = c["det"]
            det[d & t], det[d & ~t], det[~d & t] = (235, 235, 235), (40, 40, 230), (230, 120, 30)  # BGR
        row = np.hstack([fit(cv2.imread(str(c["image"]))), fit(cv2.cvtColor(truth, cv2.COLOR_GRAY2BGR)),
                         fit(det)])
        label = np.full((22, row.shape[1], 3), 32, np.uint8)
        ok = c["status"] == "ok"
        text = c["name"] + (f"  IoU {c['iou']:.3f}  P {c['precision']:.2f}  R {c['recall']:.2f}"
                            if ok else f"  {c['status']}")
        cv2.putText(label, text, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, .45, (255, 255, 255), 1, cv2.LINE_AA)
        rows += [label, row]
    cv2.imwrite(str(path), np.vstack(rows))

def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--cases", type=int, default=40, help="number of composites (default 40)")
    ap.add_argument("--seed", type=int, default=1, help="generator seed (default 1)")
    ap.add_argument("--jobs", type=int, default=1, help="analyses run in parallel (default 1)")
    ap.add_argument("--work", type=Path, default=Path("/tmp/tmaskcomp"), help="output folder")
    ap.add_argument("--real", type=Path, help="score the photos of this folder against NAME.mask.png instead")
    ap.add_argument("--masks", type=Path, help="folder of the NAME.mask.png references (default: --real's)")
    ap.add_argument("--retarget", type=Path, default=ROOT / "build/core/cli/retarget",
                    help="the retarget executable (default: the build's)")
    args = ap.parse_args()
    error = (f"{args.retarget} is missing (build retarget first)" if not args.retarget.is_file() else
             "--cases and --jobs must be positive" if args.cases < 1 or args.jobs < 1 else
             f"{args.real} is not a folder" if args.real and not args.real.is_dir() else None)
    t0 = time.monotonic()
    if not error:
        args.work.mkdir(parents=True, exist_ok=True)
        masks = args.masks or args.real
        cases = real_cases(args.real, masks) if args.real else make_cases(args.cases, args.seed, args.work)
        error = None if cases else f"no photo of {args.real} has a NAME.mask.png in {masks}"
    if error:
        print(f"tmask_composites: {error}", file=sys.stderr)
        return 2
    # The scores belong to one build: say which.
    built = time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(args.retarget.stat().st_mtime))
    print(f"{len(cases)} cases ready in {time.monotonic() - t0:.1f} s; {args.retarget} (built {built}),"
          f" {args.jobs} job(s)")
    with ThreadPoolExecutor(args.jobs) as pool:
        cases = list(pool.map(lambda c: run_case(args.retarget, c, args.work), cases))
    if args.real:
        table("photos", [(c["name"], [c]) for c in cases] + [("all", cases)])
    else:
        halves = [(h, [c for c in cases if c["half"] == h]) for h in ("tune", "held-out")]
        table("halves", halves + [("all", cases)])
        for key in ("texture", "host"):
            fams = dict.fromkeys(c[key] for c in cases)
            table(f"by {key} family", [(f, [c for c in cases if c[key] == f]) for f in fams], halves=True)
        table("by variant", [(label, [c for c in cases if bool(c[key]) == want]) for label, key, want in
                             (("object", "object", True), ("no object", "object", False),
                              ("grey", "grey", True), ("colour", "grey", False))])
    write_csv(cases, args.work / "results.csv")
    contact_sheet(cases, args.work / "worst.png")
    print(f"\n{time.monotonic() - t0:.0f} s in all; {args.work / 'results.csv'}, {args.work / 'worst.png'}")
    return 1 if any(c["status"] != "ok" for c in cases) else 0

if __name__ == "__main__":
    sys.exit(main())
