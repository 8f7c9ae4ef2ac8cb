#!/usr/bin/python3
"""Saliency retention: how much of what stands out in a photo is still in its resized version.

Usage: saliency_retention.py --photos DIR --results EVALDIR [--methods scale,crop,seam,multiop,synthesis,lqr]
                             [--lqr] [--out CSV] [--self-test]

EVALDIR holds PHOTO_METHOD.png as `retarget eval --out-dir` writes them; --lqr first makes
PHOTO_lqr.png there with ImageMagick's -liquid-rescale (liblqr) at the size of the first method's
result. For every photo and method: the share of the source's saliency mass whose patches are still
in the result. The saliency is the spectral residual of Hou and Zhang (CVPR 2007), a detector the
engine does not use, so a method is not scored by its own map. A source patch (7 x 7 at a 160-px
working size, CIELAB) is still there when some result patch is within TAU RMS CIELAB units of it:
texture re-synthesized from copies of the source counts as kept, an object erased, cut off or
squeezed does not. Prints one row per photo and the median and mean per method.
"""
import argparse, csv, os, statistics, subprocess, sys

import cv2
import numpy as np

SIDE, PATCH, TAU, DIMS = 160, 7, 6.0, 16
EXTS = (".png", ".jpg", ".jpeg", ".tif", ".tiff", ".webp")
CONVERT = "/usr/bin/convert"


def spectral_residual(bgr):
    """Hou and Zhang's spectral residual saliency at 64 px (their working size), as a map of
    bgr's size summing to 1."""
    grey = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY).astype(np.float32)
    small = cv2.resize(grey, (64, 64), interpolation=cv2.INTER_AREA)
    f = np.fft.fft2(small)
    log_amp, phase = np.log(np.abs(f) + 1e-6), np.angle(f)
    residual = log_amp - cv2.blur(log_amp, (3, 3), borderType=cv2.BORDER_REPLICATE)
    s = np.abs(np.fft.ifft2(np.exp(residual + 1j * phase))) ** 2
    s = cv2.GaussianBlur(s.astype(np.float32), (0, 0), 2.5)
    s = cv2.resize(s, (bgr.shape[1], bgr.shape[0]), interpolation=cv2.INTER_LINEAR)
    return s / max(float(s.sum()), 1e-12)


def patches(lab):
    """Every PATCH x PATCH patch of a Lab image (valid positions) as rows, and the grid shape."""
    h, w = lab.shape[:2]
    r = PATCH // 2
    win = np.lib.stride_tricks.sliding_window_view(lab, (PATCH, PATCH, 3))[:, :, 0]
    return win.reshape((h - 2 * r) * (w - 2 * r), -1).astype(np.float32), (h - 2 * r, w - 2 * r)


def nearest_distances(src, dst, basis):
    """RMS per-pixel distance from each src row to its nearest dst row, searched in a PCA space
    (basis) and measured exactly for the candidate found."""
    ps, pd = src @ basis, dst @ basis
    nd = (pd * pd).sum(1)
    out = np.empty(len(src), np.float32)
    for a in range(0, len(src), 2048):
        q = ps[a:a + 2048]
        d2 = (q * q).sum(1)[:, None] + nd[None, :] - 2.0 * q @ pd.T
        best = np.argmin(d2, 1)
        diff = src[a:a + 2048] - dst[best]
        out[a:a + 2048] = np.sqrt((diff * diff).sum(1) / (PATCH * PATCH))
    return out


def to_working(bgr, k):
    h, w = bgr.shape[:2]
    size = (max(PATCH, round(w * k)), max(PATCH, round(h * k)))
    small = cv2.resize(bgr, size, interpolation=cv2.INTER_AREA)
    return cv2.cvtColor(small.astype(np.float32) / 255.0, cv2.COLOR_BGR2Lab)


def retention(source, result):
    """Share of source's spectral-residual saliency mass whose patches are in result."""
    k = SIDE / max(source.shape[:2])  # one scale for both: a squeezed object does not match
    src_lab, res_lab = to_working(source, k), to_working(result, k)
    sal = spectral_residual(cv2.resize(source, (src_lab.shape[1], src_lab.shape[0]), interpolation=cv2.INTER_AREA))
    sp, (gh, gw) = patches(src_lab)
    rp, _ = patches(res_lab)
    centred = sp - sp.mean(0)
    basis = np.linalg.svd(centred[:: max(1, len(sp) // 4000)], full_matrices=False)[2][:DIMS].T
    d = nearest_distances(sp, rp, basis).reshape(gh, gw)
    r = PATCH // 2
    weight = sal[r:r + gh, r:r + gw]
    return float((weight * (d <= TAU)).sum() / max(weight.sum(), 1e-12))


def self_test():
    rng = np.random.default_rng(3)
    img = cv2.GaussianBlur(rng.integers(0, 256, (120, 180, 3)).astype(np.uint8), (0, 0), 1.5)
    cv2.circle(img, (60, 60), 14, (20, 40, 230), -1)
    same = retention(img, img)
    cut = retention(img, img[:, 90:])  # the disc cropped off
    squeezed = retention(img, cv2.resize(img, (60, 120), interpolation=cv2.INTER_AREA))
    print("identical %.3f, disc cropped off %.3f, squeezed to a third %.3f" % (same, cut, squeezed))
    ok = same > 0.99 and cut < same - 0.1 and squeezed < same - 0.1
    print("self-test", "passed" if ok else "FAILED")
    return ok


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--photos")
    ap.add_argument("--results")
    ap.add_argument("--methods", default="scale,crop,seam,multiop,synthesis,lqr")
    ap.add_argument("--lqr", action="store_true", help="make PHOTO_lqr.png with liblqr where missing")
    ap.add_argument("--out", help="CSV of every photo and method")
    ap.add_argument("--self-test", action="store_true")
    args = ap.parse_args()
    if args.self_test:
        return 0 if self_test() else 1
    if not args.photos or not args.results:
        ap.error("give --photos and --results (or --self-test)")
    methods = args.methods.split(",")
    rows = []
    for f in sorted(os.listdir(args.photos)):
        stem, ext = os.path.splitext(f)
        if ext.lower() not in EXTS:
            continue
        src_path = os.path.join(args.photos, f)
        source = cv2.imread(src_path, cv2.IMREAD_COLOR)
        if source is None:
            print("skipping %s: not readable" % f, file=sys.stderr)
            continue
        found = [m for m in methods if os.path.exists(os.path.join(args.results, "%s_%s.png" % (stem, m)))]
        lqr_path = os.path.join(args.results, "%s_lqr.png" % stem)
        if "lqr" in methods and args.lqr and not os.path.exists(lqr_path) and found:
            h, w = cv2.imread(os.path.join(args.results, "%s_%s.png" % (stem, found[0]))).shape[:2]
            subprocess.run([CONVERT, src_path, "-liquid-rescale", "%dx%d!" % (w, h), "-strip", "PNG24:" + lqr_path],
                           check=True)
        row = {"photo": stem}
        for m in methods:
            p = os.path.join(args.results, "%s_%s.png" % (stem, m))
            result = cv2.imread(p, cv2.IMREAD_COLOR) if os.path.exists(p) else None
            row[m] = retention(source, result) if result is not None else None
        rows.append(row)
        print("%-28s " % stem + " ".join("%s=%.3f" % (m, row[m]) for m in methods if row[m] is not None), flush=True)
    if args.out:
        with open(args.out, "w", newline="") as fh:
            w = csv.DictWriter(fh, fieldnames=["photo"] + methods)
            w.writeheader()
            w.writerows(rows)
    print("\n%-10s %7s %7s %4s" % ("method", "median", "mean", "n"))
    for m in methods:
        v = [r[m] for r in rows if r[m] is not None]
        if v:
            print("%-10s %7.3f %7.3f %4d" % (m, statistics.median(v), statistics.mean(v), len(v)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
