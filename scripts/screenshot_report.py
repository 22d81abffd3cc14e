"""Render a sample calibration report and its screenshot in headless Chromium.

    .venv/bin/python scripts/screenshot_report.py [--out docs/images/report.png] [--html FILE]

A simulated calibration (the seed's reference and actual UR5 DH tables, 40 random poses,
Gaussian position noise sigma 0.02 mm, 30 % of the poses held out; seed 3) is written as a
report, opened in headless Chromium (no network, no GPU, a throw-away profile), and the
screenshot is reduced to a 256-colour PNG. Needs `chromium` (apt-get install chromium).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

import kinecal
from kinecal._report import write_report

SEED = 3
POSES = 40
NOISE_M = 2e-5
HOLDOUT = 0.3
WINDOW = (1200, 2400)


def sample_report(path):
    """Write the sample report to ``path``; returns the calibration result."""
    rng = np.random.default_rng(SEED)
    nominal = kinecal.load_robot("ur5-seed")
    actual = kinecal.load_robot("ur5-seed-actual")
    q = kinecal.random_configurations(nominal, POSES, rng)
    data = kinecal.simulate_measurements(actual, q, rng, noise=NOISE_M, source="simulated (ur5-seed-actual)")
    fit, held = kinecal.split_holdout(len(data), HOLDOUT, rng)
    result = kinecal.calibrate(nominal, data.subset(fit))
    provenance = {"seed": SEED, "command": " ".join(["python"] + sys.argv),
                  "simulation": f"{POSES} random poses of ur5-seed-actual, position noise sigma "
                                f"{NOISE_M * 1e3} mm per axis, {HOLDOUT:.0%} held out"}
    write_report(path, result, holdout=data.subset(held), data=data.subset(fit), provenance=provenance)
    return result


def chromium():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    sys.exit("error: chromium not found (apt-get install -y chromium)")


def screenshot(html, png, size=WINDOW):
    """Headless Chromium screenshot of ``html`` to ``png``."""
    with tempfile.TemporaryDirectory() as profile:
        cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
               f"--user-data-dir={profile}", f"--screenshot={png}", f"--window-size={size[0]},{size[1]}",
               Path(html).resolve().as_uri()]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)


def shrink(png):
    """Reduce a screenshot to 256 colours (a report is mostly flat colour)."""
    from PIL import Image
    with Image.open(png) as im:
        small = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT, dither=Image.Dither.NONE)
    small.save(png, optimize=True)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/images/report.png", help="screenshot PNG to write")
    ap.add_argument("--html", help="also keep the report here (default: a temporary file)")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        html = Path(args.html or os.path.join(tmp, "report.html"))
        result = sample_report(html)
        screenshot(html, args.out)
        shrink(args.out)
    print(f"report {html} ({html.stat().st_size if html.exists() else 0} bytes), "
          f"screenshot {args.out} ({os.path.getsize(args.out)} bytes); "
          f"fit rms {result.rms_mm:.4f} mm")


if __name__ == "__main__":
    main()
