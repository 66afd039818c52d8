"""Drive a preview page in headless Chromium (selenium): the tests' and docs/preview.md screenshots' code.

    with PreviewBrowser() as b:
        b.load("out/preview.html")
        state = b.seek(0.62)                 # what the page drew (frame, values, aperture)
        png = b.face_png(0)                  # the first face's pixels
        opening_rows(png)                    # rows of mouth opening (cavity or teeth) in it

Uses Debian's /usr/bin/chromium and its matching /usr/bin/chromedriver (../shared/BROWSER.md), so
selenium-manager never goes to the network. A missing browser is an error, not a skip.
"""

from __future__ import annotations

import io
import os
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from animatronic.errors import ConfigError

CHROMIUM = "/usr/bin/chromium"
CHROMEDRIVER = "/usr/bin/chromedriver"
OPENING_RGB = ((0x5A, 0x00, 0x10), (0xF2, 0xEF, 0xE6))   # the cavity and the teeth inside it
SKIN_RGB = (0xE9, 0xB9, 0x9A)
TOLERANCE = 24                                          # anti-aliased edges; H.264 needs about 40


def find_browser() -> tuple[str, str]:
    """(chromium, chromedriver) paths; ConfigError naming the Debian packages when one is missing."""
    chromium = CHROMIUM if os.path.exists(CHROMIUM) else shutil.which("chromium")
    driver = CHROMEDRIVER if os.path.exists(CHROMEDRIVER) else shutil.which("chromedriver")
    if not chromium or not driver:
        raise ConfigError("headless Chromium not found: apt-get install chromium chromium-driver "
                          "(./dev installs them)")
    return chromium, driver


class PreviewBrowser:
    """One headless Chromium for any number of pages (starting it takes about 0.5 s)."""

    def __init__(self, width: int = 1100, height: int = 900) -> None:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service

        os.environ.setdefault("SE_OFFLINE", "true")
        os.environ.setdefault("SE_AVOID_STATS", "true")
        chromium, driver = find_browser()
        self._profile = tempfile.mkdtemp(prefix="animatronic-chromium-")
        opts = webdriver.ChromeOptions()
        opts.binary_location = chromium
        for flag in ("--headless=new", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                     f"--window-size={width},{height}", "--force-device-scale-factor=1", "--hide-scrollbars",
                     "--autoplay-policy=no-user-gesture-required", "--mute-audio",
                     f"--user-data-dir={self._profile}"):
            opts.add_argument(flag)
        self.driver = webdriver.Chrome(options=opts, service=Service(driver))

    def __enter__(self) -> "PreviewBrowser":
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def close(self) -> None:
        try:
            self.driver.quit()
        finally:
            shutil.rmtree(self._profile, ignore_errors=True)

    def load(self, page: str | os.PathLike[str], timeout: float = 10.0) -> float:
        """Open the page from its file URL; wait until it is ready (and its audio has metadata).
        Returns the seconds from the request to ready."""
        started = time.perf_counter()
        self.driver.get(Path(page).resolve().as_uri())
        while True:
            ready = self.driver.execute_script(
                "const a = document.querySelector('audio');"
                "return window.previewReady === true && (!a || a.readyState >= 1);")
            if ready:
                return time.perf_counter() - started
            if time.perf_counter() - started > timeout:
                raise TimeoutError(f"{page}: not ready after {timeout} s")
            time.sleep(0.01)

    def seek(self, t: float) -> dict:
        return self.driver.execute_script("return window.seek(arguments[0])", t)

    def script(self, code: str, *args: object):
        return self.driver.execute_script(code, *args)

    def face_png(self, index: int = 0) -> bytes:
        return self.driver.find_element("id", f"face-{index}").screenshot_as_png

    def page_png(self) -> bytes:
        return self.driver.find_element("tag name", "body").screenshot_as_png


def pixels(png: bytes) -> np.ndarray:
    from PIL import Image
    return np.asarray(Image.open(io.BytesIO(png)).convert("RGB")).astype(int)


def colour_mask(rgb: np.ndarray, colour: tuple[int, int, int], tolerance: int = TOLERANCE) -> np.ndarray:
    return np.all(np.abs(rgb - np.asarray(colour)) <= tolerance, axis=-1)


def opening_rows(png_or_rgb: bytes | np.ndarray, tolerance: int = TOLERANCE) -> int:
    """Height in pixel rows of the mouth opening (cavity and teeth), first to last row; 0 if none."""
    rgb = pixels(png_or_rgb) if isinstance(png_or_rgb, bytes) else png_or_rgb
    mask = np.zeros(rgb.shape[:2], dtype=bool)
    for colour in OPENING_RGB:
        mask |= colour_mask(rgb, colour, tolerance)
    rows = np.flatnonzero(mask.any(axis=1))
    return int(rows[-1] - rows[0] + 1) if len(rows) else 0


def skin_fraction(png_or_rgb: bytes | np.ndarray, tolerance: int = TOLERANCE) -> float:
    """Share of pixels in the face's skin colour (a blank screenshot has none)."""
    rgb = pixels(png_or_rgb) if isinstance(png_or_rgb, bytes) else png_or_rgb
    return float(colour_mask(rgb, SKIN_RGB, tolerance).mean())
