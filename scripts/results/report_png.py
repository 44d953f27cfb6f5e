"""docs/report.png, the README's picture: the report of ``python -m sns_vs_qp run --quick``
(into a folder named ``quick-run``), shot by headless Chromium at the report's page width."""

from __future__ import annotations

import shutil
import subprocess

from .common import Context, run_package

NAME = "report.png"
#: The browser and its options: no state, no network of its own, the window of the shot.
CHROMIUM = ("--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
            "--disable-component-update", "--disable-sync", "--no-first-run", "--hide-scrollbars",
            "--window-size=1400,1640")


def make(ctx: Context) -> None:
    folder = ctx.scratch / "quick-run"
    run_package(["run", "--quick", "--no-progress", "--out", str(folder)])
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        raise RuntimeError("report.png: no chromium on the PATH")
    target = ctx.pictures / NAME
    subprocess.run([browser, *CHROMIUM, f"--user-data-dir={ctx.scratch / 'chrome'}", f"--screenshot={target}",
                    f"file://{folder / 'report.html'}"], check=True, capture_output=True)
    print(f"wrote {target}")
