"""Headless Chromium for page tests: where it is, and the text of one element after a page has loaded."""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

CHROMIUM_NAMES = ("chromium", "chromium-browser", "google-chrome")


def chromium() -> str:
    """The browser binary; skips the test where there is none, and fails under CI (which installs it)."""
    for name in CHROMIUM_NAMES:
        if path := shutil.which(name):
            return path
    if os.environ.get("CI"):
        pytest.fail("headless Chromium is required in CI (.ci/run installs Debian's chromium) but was not found")
    pytest.skip("Chromium not installed (apt-get install chromium)")


def element_text(page: Path, element_id: str, *, budget_ms: int = 15000) -> str:
    """Load ``page`` from disk in headless Chromium, let its scripts run, and return the text of the element
    with ``element_id`` in the resulting DOM ("" if absent)."""
    with tempfile.TemporaryDirectory() as profile:
        res = subprocess.run(
            [chromium(), "--headless", "--no-sandbox", "--disable-gpu", "--no-first-run",
             "--disable-background-networking", "--disable-component-update", "--disable-sync",
             "--autoplay-policy=no-user-gesture-required", "--allow-file-access-from-files",
             f"--user-data-dir={profile}", f"--virtual-time-budget={budget_ms}", "--dump-dom",
             page.resolve().as_uri()],
            capture_output=True, text=True, timeout=120, check=False)
    m = re.search(rf"id=\"?{re.escape(element_id)}\"?[^>]*>([^<]*)<", res.stdout)
    return m.group(1) if m else ""
