"""Screenshots of every tab of a run's recording, as Rerun's web viewer shows it in a browser.

Opens ``RUN_DIR/recording.rrd`` in Rerun's web viewer (``rerun --serve-web``) on local ports, loads
it in headless Chromium driven by Playwright, waits for the recording to stream in, then shows
each tab of the recording's layout in turn (the same layout, sent again with that tab active)
and writes ``<prefix><n>_<tab>.png`` into the output folder, palette-compressed.

Needs a Chromium and Playwright's Python package (not part of the project's dependencies)::

    apt-get install chromium && pip install playwright     # no `playwright install` needed
    python experiments/screenshot_recording.py outputs/DATE/TIME -o shots/ --prefix default_

The browser runs on the CPU (SwiftShader); allow about two minutes for a 30 MB recording to
stream in (``--wait``). Each tab is taken once the page has changed and then stopped changing.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

import rerun as rr
import rerun.blueprint as rrb
from rerun.chunk import RrdReader

from admittance_bench.episode import load
from admittance_bench.record.blueprint import build
from admittance_bench.record.layout import poses_of
from admittance_bench.record.rate_map import rate_map_blueprint, rate_map_scores
from admittance_bench.run.app import EXPERIMENTS

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--use-angle=swiftshader", "--enable-unsafe-swiftshader", "--no-sandbox",
    "--disable-background-networking", "--disable-component-update", "--disable-sync",
    "--no-first-run", "--disable-quic",
]  # fmt: skip


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def layout_of(run_dir: Path) -> tuple[str, str, list[rrb.Container], str]:
    """(application id, recording id, the tabs of the recording's layout, its timeline), the
    layout rebuilt as the recorder built it from the run's files."""
    (recording,) = RrdReader(run_dir / "recording.rrd").recordings()
    metrics = json.loads((run_dir / "metrics.json").read_text())
    experiment = metrics.get("experiment")
    if isinstance(metrics.get("rate_map"), dict):
        rates, scores = rate_map_scores(metrics["rate_map"])
        layout = rate_map_blueprint(list(metrics["rate_map"]["summary"]), rates, scores)
        timeline = "rate_index"
    else:
        episode = load(run_dir)
        # the scene of the last part that logged body poses, as the run recorded it
        posed = [p for p in EXPERIMENTS.get(experiment, ()) if any(
            k.startswith(p + "/") and k.endswith("/robot/xpos") for k in episode
        )]  # fmt: skip
        episode = poses_of(episode, posed[-1] if posed else None)
        scene = any(k.endswith("xpos") for k in episode)
        joint = metrics.get("config", {}).get("experiment", {}).get("tracking", {}).get("joint")
        layout, _ = build(episode, experiment, tested_joint=joint or "right_s1", scene=scene)
        timeline = "sim_time"
    root = layout.root_container
    tabs = list(root.contents) if isinstance(root, rrb.Tabs) else [root]
    return recording.application_id, recording.recording_id, tabs, timeline


def showing(tabs: list[rrb.Container], active: int, timeline: str) -> rrb.Blueprint:
    """The layout with tab ``active`` shown and the side panels folded away."""
    return rrb.Blueprint(
        rrb.Tabs(*tabs, active_tab=active),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(timeline=timeline, state="collapsed", play_state="paused"),
        auto_views=False,
        auto_layout=False,
    )


def settled(page: Any, before: bytes, every: float, limit: float = 300.0) -> bytes:
    """A screenshot once the page differs from ``before`` and has stopped changing (two shots
    ``every`` [s] apart alike), or the last one after ``limit`` [s]."""
    shot = page.screenshot()
    waited = 0.0
    while waited < limit:
        page.wait_for_timeout(every * 1000)
        waited += every
        again = page.screenshot()
        if again == shot and again != before:
            return bytes(again)
        shot = again
    return bytes(shot)


def compress(png: Path) -> None:
    """Re-save as a 256-colour palette PNG (a screenshot of plots has few colours)."""
    from PIL import Image

    with Image.open(png) as img:
        small = img.convert("RGB").quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    small.save(png, optimize=True)


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("run_dir", type=Path, help="a run folder with recording.rrd")
    parser.add_argument("-o", "--output", type=Path, default=Path("screenshots"))
    parser.add_argument("--prefix", default="", help="file name prefix, e.g. default_")
    parser.add_argument("--wait", type=float, default=120.0, help="[s] for the data to stream in")
    parser.add_argument("--settle", type=float, default=10.0, help="[s] between checks")
    parser.add_argument("--size", default="1280x800", help="viewport WIDTHxHEIGHT [px]")
    args = parser.parse_args(argv)
    rrd = args.run_dir / "recording.rrd"
    if not rrd.is_file():
        sys.exit(f"run_dir: {str(args.run_dir)!r} holds no recording.rrd")
    width, height = (int(v) for v in args.size.split("x"))
    app_id, recording_id, tabs, timeline = layout_of(args.run_dir)
    args.output.mkdir(parents=True, exist_ok=True)
    grpc, web = free_port(), free_port()
    log = tempfile.TemporaryFile()
    viewer = subprocess.Popen(
        ["rerun", str(rrd), "--serve-web", "--bind", "127.0.0.1", "--port", str(grpc),
         "--web-viewer-port", str(web), "--renderer", "webgl"],
        stdout=log, stderr=subprocess.STDOUT, start_new_session=True,
    )  # fmt: skip
    try:
        from playwright.sync_api import sync_playwright

        time.sleep(5.0)
        proxy = f"rerun+http://127.0.0.1:{grpc}/proxy"
        url = f"http://127.0.0.1:{web}/?url={proxy}&renderer=webgl"
        # the layouts go to the recording being shown (its ids), with nothing else
        stream = rr.RecordingStream(app_id, recording_id=recording_id, send_properties=False)
        stream.connect_grpc(proxy)
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=CHROMIUM, headless=True, args=FLAGS)
            page = browser.new_page(viewport={"width": width, "height": height})
            page.goto(url)
            print(f"loading {rrd} ({rrd.stat().st_size / 1e6:.0f} MB), at least {args.wait:.0f} s")
            page.wait_for_timeout(args.wait * 1000)
            last = settled(page, b"", args.settle)  # the recording streamed in and drawn
            for i, tab in enumerate(tabs):
                stream.send_blueprint(
                    showing(tabs, i, timeline), make_active=True, make_default=False
                )
                last = settled(page, last, args.settle)
                name = re.sub(r"[^A-Za-z0-9]+", "_", str(tab.name or f"tab{i}")).strip("_")
                out = args.output / f"{args.prefix}{i}_{name.lower()}.png"
                out.write_bytes(last)
                compress(out)
                print(f"{out} ({out.stat().st_size / 1e3:.0f} kB)")
            browser.close()
        stream.disconnect()
    finally:  # the rerun command and the viewer server it starts: its whole process group
        os.killpg(viewer.pid, signal.SIGTERM)
        viewer.wait(timeout=30)


if __name__ == "__main__":
    main()
