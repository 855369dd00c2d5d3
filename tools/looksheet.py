#!/usr/bin/python3
"""looksheet.py - the look sheet of docs/look.md: Understory's renders of
seeds 13-16 at the reference camera, close-ups of bark, moss, a sapling and
bushes (seed 13, each over a recipe that keeps only the kind shown: STUDIO),
and the look statistics (the issue's definitions, below) of ours
beside the reference's, as numbers.

  /usr/bin/python3 tools/looksheet.py --out docs/look/sheet.png
      the committed sheet: our pictures only, the reference's figures as
      numbers (REFERENCE_FIGURES below, measured on its five views);
  /usr/bin/python3 tools/looksheet.py --reference DIR --out side-by-side.png
      the full side-by-side for a reader who has the reference pictures
      (DIR/look-scenes.jpg: a 2 x 2 sheet of four views, DIR/look-hero.jpg):
      each reference view beside one of our seeds, the statistics measured
      on both. The reference pictures are not part of the repository and
      must never be committed, not even inside a composite: write this one
      outside the tree.
  --table      print the statistics of seeds 13-20 against the reference's
               range widened by 10 % (docs/look.md) and exit.

Needs Debian's python3-pil and python3-numpy, and a built
build/bin/understory (--bin to use another). Renders at 1280 x 720, 4x MSAA,
ambient occlusion on, bob at t = 0 (understory render's defaults).

Look statistics of a picture, scaled to 600 px wide (the reference views'
size), on the ground part (rows below the top 30 %): luma mean (Rec. 709
weights); coarse contrast, the standard deviation of luma after a further
1/16 box downscale; fine contrast, the standard deviation of luma minus its
coarse version (bilinearly upscaled); mean HSV saturation; the share of
green-dominant pixels (g > 1.05 r and g > 1.1 b).
"""
import argparse
import os
import struct
import subprocess
import sys
import tempfile

import numpy as np
from PIL import Image, ImageDraw, ImageFont

KEYS = ["luma", "coarse_sd", "fine_sd", "sat", "green"]
# The reference's five views (look-scenes.jpg's four, look-hero.jpg), measured
# with the statistics below.
REFERENCE_FIGURES = [
    dict(luma=0.247, coarse_sd=0.091, fine_sd=0.068, sat=0.422, green=0.266),
    dict(luma=0.318, coarse_sd=0.078, fine_sd=0.088, sat=0.426, green=0.260),
    dict(luma=0.257, coarse_sd=0.093, fine_sd=0.082, sat=0.366, green=0.207),
    dict(luma=0.305, coarse_sd=0.067, fine_sd=0.080, sat=0.449, green=0.207),
    dict(luma=0.236, coarse_sd=0.054, fine_sd=0.066, sat=0.397, green=0.195),
]
W, H = 1280, 720


def stats(img):
    img = img.convert("RGB")
    img = img.resize((600, max(1, round(img.size[1] * 600 / img.size[0]))), Image.BOX)
    a = np.asarray(img, dtype=np.float32) / 255.0
    h = a.shape[0]
    g = a[int(h * 0.30):, :, :]
    y = 0.2126 * g[..., 0] + 0.7152 * g[..., 1] + 0.0722 * g[..., 2]
    gh, gw = y.shape
    small = np.asarray(Image.fromarray((y * 255).astype(np.uint8)).resize((max(1, gw // 16), max(1, gh // 16)), Image.BOX),
                       dtype=np.float32) / 255
    up = np.asarray(Image.fromarray((small * 255).astype(np.uint8)).resize((gw, gh), Image.BILINEAR), dtype=np.float32) / 255
    mx, mn = g.max(axis=2), g.min(axis=2)
    sat = np.where(mx > 0, (mx - mn) / np.maximum(mx, 1e-6), 0)
    r, gg, b = g[..., 0], g[..., 1], g[..., 2]
    green = (gg > r * 1.05) & (gg > b * 1.1)
    return dict(luma=float(y.mean()), coarse_sd=float(small.std()), fine_sd=float((y - up).std()),
                sat=float(sat.mean()), green=float(green.mean()))


def widened(figs):
    """The reference's range per statistic, widened by 10 % at both ends (lo * 0.9, hi * 1.1)."""
    return {k: (min(f[k] for f in figs) * 0.9, max(f[k] for f in figs) * 1.1) for k in KEYS}


def render(bin_, out, seed, extra=()):
    subprocess.run([bin_, "render", "--seed", str(seed), "--width", str(W), "--height", str(H), "--out", out, *extra],
                   check=True, stderr=subprocess.DEVNULL)
    return Image.open(out).convert("RGB")


def floats(path):
    with open(path, "rb") as f:
        d = f.read()
    return np.frombuffer(d, dtype="<f4")


# Close-ups: seed 13 on the default map with a recipe keeping only the kind
# shown (so nothing stands in front of it).
STUDIO = {
    "bark": {"foliage": {"sapling": {"density": 0}, "bush": {"density": 0}, "shrub": {"density": 0}}},
    "moss": {"foliage": {"sapling": {"density": 0}, "bush": {"density": 0}, "shrub": {"density": 0},
                         "tree": {"density": 0}}},
    "sapling": {"foliage": {"sapling": {"density": 0.4, "channel": "none"}, "bush": {"density": 0},
                            "shrub": {"density": 0}, "tree": {"density": 0}}},
    "bushes": {"foliage": {"sapling": {"density": 0}, "bush": {"density": 30, "channel": "none"},
                           "shrub": {"density": 0}, "tree": {"density": 0}}},
}


def closeup_cameras(bin_, tmp):
    """Close-up cameras over seed 13's studio scenes (STUDIO): the tree
    nearest (6, 6), the most open moss near (4, 4), the sapling nearest
    (5, 5), the bushes around (5, 5). Returns {name: (recipe file, eye, target)}."""
    import json
    cams = {}
    for name, rec in STUDIO.items():
        rp = os.path.join(tmp, f"r_{name}.json")
        with open(rp, "w") as f:
            json.dump(rec, f)
        d = os.path.join(tmp, f"s_{name}")
        subprocess.run([bin_, "generate", "--seed", "13", "--recipe", rp, "--out", d], check=True,
                       stdout=subprocess.DEVNULL)
        hm = floats(os.path.join(d, "height.f32")).reshape(256, 256)
        var = floats(os.path.join(d, "variant.f32")).reshape(256, 256)

        def ground(x, y):
            i = min(255, max(0, int(x * 256 / 15))); j = min(255, max(0, int(y * 256 / 15)))
            return float(hm[j, i])

        def nearest(kind, px, py, lo=2.0, hi=12.0):
            m = floats(os.path.join(d, "instances", kind + ".bin")).reshape(-1, 16)
            m = [v for v in m if lo < v[12] < hi and lo < v[13] < hi]
            return min(m, key=lambda v: (v[12] - px) ** 2 + (v[13] - py) ** 2)

        if name == "bark":
            m = nearest("tree", 6, 6)
            tx, ty = float(m[12]), float(m[13])
            r = 0.3 * float((m[0] ** 2 + m[1] ** 2 + m[2] ** 2) ** 0.5)   # the trunk's radius near the foot
            l = (tx * tx + ty * ty) ** 0.5
            ex, ey = tx - tx / l * (r + 0.3), ty - ty / l * (r + 0.3)
            g = ground(tx, ty)
            cams[name] = (rp, (ex, ey, g + 1.15), (tx, ty, g + 0.95))
        elif name == "moss":
            best = None
            for j in range(40, 110, 2):
                for i in range(40, 110, 2):
                    if best is None or var[j, i] < best[0]:
                        best = (float(var[j, i]), (i + 0.5) * 15 / 256, (j + 0.5) * 15 / 256)
            _, x, y = best
            g = ground(x, y)
            cams[name] = (rp, (x - 0.3, y - 0.3, g + 0.5), (x + 0.05, y + 0.05, g))
        elif name == "sapling":
            # the tallest of the saplings within 2 m of (5, 5)
            ms = floats(os.path.join(d, "instances", "sapling.bin")).reshape(-1, 16)
            ms = [v for v in ms if (v[12] - 5) ** 2 + (v[13] - 5) ** 2 < 4.0]
            m = max(ms, key=lambda v: v[10])
            x, y, z, hgt = float(m[12]), float(m[13]), float(m[14]), 0.7 * float(m[10])
            cams[name] = (rp, (x - 0.55, y - 0.55, z + 0.55 * hgt + 0.1), (x, y, z + 0.5 * hgt))
        else:
            x, y = 5.0, 5.0
            g = ground(x, y)
            cams[name] = (rp, (x - 0.75, y - 0.75, g + 0.55), (x, y, g + 0.05))
    return cams


def font(size):
    for p in ("/usr/share/fonts/truetype/dejavu/DejaVuSansMono.ttf", "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf"):
        if os.path.exists(p):
            return ImageFont.truetype(p, size)
    return ImageFont.load_default()


def label(img, text, f):
    d = ImageDraw.Draw(img)
    x0, y0, x1, y1 = d.textbbox((0, 0), text, font=f)
    d.rectangle((0, 0, x1 - x0 + 12, y1 - y0 + 8), fill=(0, 0, 0))
    d.text((6, 3 - y0), text, fill=(255, 255, 255), font=f)
    return img


def fmt(s):
    return "  ".join(f"{k} {s[k]:.3f}" for k in KEYS)


def reference_views(ref_dir):
    sheet = Image.open(os.path.join(ref_dir, "look-scenes.jpg")).convert("RGB")
    sw, sh = sheet.size
    views = [sheet.crop((x, y, x + sw // 2 - 4, y + sh // 2 - 4)) for y in (0, sh // 2 + 2) for x in (0, sw // 2 + 2)]
    views.append(Image.open(os.path.join(ref_dir, "look-hero.jpg")).convert("RGB"))
    return views


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--out", default="docs/look/sheet.png")
    ap.add_argument("--bin", default="build/bin/understory")
    ap.add_argument("--reference", help="directory with look-scenes.jpg and look-hero.jpg (never commit the result)")
    ap.add_argument("--table", action="store_true", help="print seeds 13-20 against the widened range and exit")
    a = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        ref_figs = REFERENCE_FIGURES
        if a.reference:
            ref_views = reference_views(a.reference)
            ref_figs = [stats(v) for v in ref_views]
        rng = widened(ref_figs)
        if a.table:
            print("| seed | " + " | ".join(KEYS) + " |")
            print("| --- |" + " --- |" * len(KEYS))
            print("| reference +-10 % | " + " | ".join(f"{rng[k][0]:.3f}-{rng[k][1]:.3f}" for k in KEYS) + " |")
            bad = 0
            for seed in range(13, 21):
                s = stats(render(a.bin, os.path.join(tmp, f"s{seed}.png"), seed))
                cells = []
                for k in KEYS:
                    ok = rng[k][0] <= s[k] <= rng[k][1]
                    bad += not ok
                    cells.append(f"{s[k]:.3f}" + ("" if ok else " (out)"))
                print(f"| {seed} | " + " | ".join(cells) + " |")
            print(f"{bad} statistics outside the widened range")
            return 1 if bad else 0
        seeds = [render(a.bin, os.path.join(tmp, f"s{s}.png"), s) for s in (13, 14, 15, 16)]
        seed_stats = [stats(im) for im in seeds]
        cams = closeup_cameras(a.bin, tmp)
        close = {}
        for name, (rp, eye, target) in cams.items():
            extra = ["--recipe", rp, "--eye", ",".join(f"{v:.3f}" for v in eye),
                     "--target", ",".join(f"{v:.3f}" for v in target), "--fov", "50"]
            close[name] = render(a.bin, os.path.join(tmp, f"c_{name}.png"), 13, extra)
        f, fs = font(22), font(17)
        if a.reference:
            # each reference view beside one of ours, then the hero beside seed 13's close-ups
            pw, ph = 640, 360
            out = Image.new("RGB", (2 * pw, 4 * ph + ph // 2 * 2 + 60), (32, 32, 32))
            for i in range(4):
                rv = ref_views[i].resize((pw, ph), Image.LANCZOS)
                out.paste(label(rv, f"reference view {i + 1}: {fmt(ref_figs[i])}", fs), (0, i * ph))
                out.paste(label(seeds[i].resize((pw, ph), Image.LANCZOS), f"seed {13 + i}: {fmt(seed_stats[i])}", fs), (pw, i * ph))
            hero = ref_views[4]
            hw = 2 * pw
            hh = round(hero.size[1] * hw / hero.size[0])
            hero = label(hero.resize((hw, hh), Image.LANCZOS), f"reference hero view: {fmt(ref_figs[4])}", fs)
            out = out.crop((0, 0, 2 * pw, 4 * ph + hh + ph // 2))
            out.paste(hero, (0, 4 * ph))
            for i, name in enumerate(("bark", "moss", "sapling", "bushes")):
                out.paste(label(close[name].resize((pw // 2, ph // 2), Image.LANCZOS), name, fs), (i * pw // 2, 4 * ph + hh))
        else:
            pw, ph = 640, 360
            lines = ["look statistics (600 px wide, ground below the top 30 %): " + ", ".join(KEYS),
                     "reference, five views:"]
            lines += ["  view %d   %s" % (i + 1, fmt(s)) for i, s in enumerate(ref_figs)]
            lines += ["  range +-10 %%: %s" % "  ".join(f"{k} {rng[k][0]:.3f}-{rng[k][1]:.3f}" for k in KEYS),
                      "Understory (default map and recipe, reference camera, 1280 x 720):"]
            lines += ["  seed %d  %s" % (13 + i, fmt(s)) for i, s in enumerate(seed_stats)]
            th = 26 * len(lines) + 20
            out = Image.new("RGB", (2 * pw, 2 * ph + ph // 2 + th), (24, 24, 24))
            for i in range(4):
                out.paste(label(seeds[i].resize((pw, ph), Image.LANCZOS), f"seed {13 + i}", f), ((i % 2) * pw, (i // 2) * ph))
            for i, name in enumerate(("bark", "moss", "sapling", "bushes")):
                out.paste(label(close[name].resize((pw // 2, ph // 2), Image.LANCZOS), name, f), (i * pw // 2, 2 * ph))
            d = ImageDraw.Draw(out)
            for i, t in enumerate(lines):
                d.text((12, 2 * ph + ph // 2 + 10 + 26 * i), t, fill=(235, 235, 235), font=fs)
        os.makedirs(os.path.dirname(os.path.abspath(a.out)), exist_ok=True)
        out.save(a.out, optimize=True)
        print(f"wrote {a.out} ({out.size[0]} x {out.size[1]})")
        for name, (_, eye, target) in cams.items():
            print(f"  {name}: --eye {','.join(f'{v:.3f}' for v in eye)} --target {','.join(f'{v:.3f}' for v in target)}")
        for i, s in enumerate(seed_stats):
            print(f"  seed {13 + i}: {fmt(s)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
