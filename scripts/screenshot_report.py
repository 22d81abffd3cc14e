"""Screenshot of the demo's calibration report in headless Chromium.

    .venv/bin/python scripts/screenshot_report.py [--out docs/images/report.png] [--keep DIR]

Runs ``kinecal demo`` (the seed's simulation, fixed seed) into a temporary folder, opens its
``report.html`` in headless Chromium (a throw-away profile, no network, no GPU) at
1200 x 2400 pixels, and reduces the screenshot to a 256-colour PNG. Needs ``chromium``
(``apt-get install -y chromium``). Prints the sizes and the report's image count, and fails
if the report references anything outside itself.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

WINDOW = (1200, 2400)


def chromium() -> str:
    for name in ("chromium", "chromium-browser", "google-chrome"):
        exe = shutil.which(name)
        if exe:
            return exe
    sys.exit("error: chromium not found (apt-get install -y chromium)")


def screenshot(html, png, size=WINDOW) -> None:
    """Headless Chromium screenshot of the file ``html`` to ``png``."""
    with tempfile.TemporaryDirectory() as profile:
        cmd = [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
               "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
               f"--user-data-dir={profile}", f"--screenshot={Path(png).resolve()}",
               f"--window-size={size[0]},{size[1]}", Path(html).resolve().as_uri()]
        subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=120)


def shrink(png) -> None:
    """Reduce a screenshot to 256 colours (a report is mostly flat colour)."""
    from PIL import Image
    with Image.open(png) as im:
        small = im.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT,
                                           dither=Image.Dither.NONE)
    small.save(png, optimize=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="docs/images/report.png", help="screenshot PNG to write")
    ap.add_argument("--keep", metavar="DIR", help="run the demo into DIR and keep its files")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(args.keep or tmp)
        subprocess.run([sys.executable, "-m", "kinecal.cli", "demo", "--out", str(folder)], check=True,
                       stdout=subprocess.DEVNULL)
        html = folder / "report.html"
        text = html.read_text(encoding="utf-8")
        external = re.findall(r'(?:src|href)="(?!data:)([^"]*)"', text) + re.findall(r"https?://", text)
        if external:
            sys.exit(f"error: {html} references {external[:3]}")
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        screenshot(html, args.out)
        shrink(args.out)
        n_img = text.count('src="data:image/png;base64,')
        print(f"{html}: {len(text)} bytes, {n_img} embedded PNG images; "
              f"{args.out}: {Path(args.out).stat().st_size} bytes")
    return 0


if __name__ == "__main__":
    sys.exit(main())
