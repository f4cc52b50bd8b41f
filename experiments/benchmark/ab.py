"""The speed of this tree against a git ref, in alternation, as ratios to bare ``mj_step``.

Usage::

    python experiments/benchmark/ab.py --ref main                  # every row, 3 rounds
    python experiments/benchmark/ab.py --ref main --rows single b64 contact_env --rounds 5

The ref's files are exported (``git archive``) into a cache folder (one per commit, kept for the
next call: its numba cache is warm then) and run with that folder first on ``PYTHONPATH`` and the
editable install's import hook of this environment removed, so that the ref's code runs, not this
tree's (each child process checks where ``admittance_bench`` came from). The ref's contact plugin
is this environment's library when ``compliant_env.c`` is the same in both, else the ref's source
built with CMake into its folder (``ADMITTANCE_BENCH_PLUGIN``).

Each round runs one child process per side (the order alternates from round to round), and each
child measures every requested row once, after a warm-up episode (imports, compiled kernels):

- ``bare``: 2000 ``mj_step`` calls on the benchmark scene from ``home``, zero control [µs/step];
- ``single``, ``b64``: ``experiment=benchmark``'s closed loop (full_stack, recorder logging on),
  one episode at B = 1 and at B = ``--batch``, per physics step (per run) over bare ``mj_step``;
- ``press_single``, ``press_b64``: the same for ``experiment.benchmark.task=press3d``, over bare
  ``mj_step`` of the press scene;
- ``contact_env``, ``press3d_env``: ``--env-steps`` steps of the Gymnasium environment
  (``gymnasium.make``, zero action) over the ``mj_step`` calls they make (10 per control step),
  those timed on the same model from the same state; ``*_dm`` rows (with ``--layers``): the same
  through dm_env's ``Environment.step`` and through ``BaxterPhysics.step`` alone (the left arm's
  hold and ``mj_step``), to tell the layers apart.

Every ratio is CPU time (the process's own: what other processes take on a shared machine is left
out) over the mean of two bare ``mj_step`` runs timed just before and just after it. The table
gives the median over the rounds, the spread in brackets, and the current/ref quotient. No test
asserts these times.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path
from typing import Any

ROWS = ("bare", "single", "b64", "press_single", "press_b64", "contact_env", "press3d_env")
LABELS = {
    "bare": "bare mj_step, benchmark scene [µs, CPU]",
    "single": "single closed loop / bare",
    "b64": "B = {batch} / bare",
    "press_single": "press3d single / bare (press scene)",
    "press_b64": "press3d B = {batch} / bare (press scene)",
    "contact_env": "Contact-v0 step / its 10 mj_step",
    "contact_env_dm": "Contact-v0 dm_env step / its 10 mj_step",
    "contact_env_physics": "Contact-v0 physics.step(10) / its 10 mj_step",
    "press3d_env": "Press3d-v0 step / its 10 mj_step",
    "press3d_env_dm": "Press3d-v0 dm_env step / its 10 mj_step",
    "press3d_env_physics": "Press3d-v0 physics.step(10) / its 10 mj_step",
}
BARE_STEPS = 2000
CACHE = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "admittance-bench-ab"
ROOT = Path(__file__).resolve().parents[2]
STANDARD_FINDERS = ("importlib._bootstrap", "importlib._bootstrap_external", "_frozen_importlib",
                    "_frozen_importlib_external")  # fmt: skip


# --- the child: measure in the tree on sys.path[0] -------------------------------------------


def _timed(benchmark, cfg):  # type: ignore[no-untyped-def]
    """``benchmark.time_stack``'s (wall, cpu, episode); a run that stopped raises its error (a
    ref from before the typed stop returns the tuple or raises itself)."""
    result = benchmark.time_stack(cfg, benchmark._quiet)
    if hasattr(result, "error"):
        raise result.error
    return result


def _use_tree(root: Path) -> None:
    """Import ``admittance_bench`` from ``root``: drop import hooks (an editable install's) that
    would resolve it elsewhere, and fail loudly if it still comes from somewhere else."""
    sys.path.insert(0, str(root))
    for finder in list(sys.meta_path):
        find_spec = getattr(finder, "find_spec", None)
        if find_spec is None or finder.__class__.__module__ in STANDARD_FINDERS:
            continue
        try:
            spec = find_spec("admittance_bench", None)
        except Exception:  # noqa: BLE001 (a foreign finder: leave it)
            continue
        if spec is not None and not str(spec.origin or "").startswith(str(root)):
            sys.meta_path.remove(finder)
    import admittance_bench

    where = Path(admittance_bench.__file__).resolve()
    if not str(where).startswith(str(root.resolve())):
        raise SystemExit(f"ab.py: admittance_bench imported from {where}, not from {root}")


def _cpu() -> float:
    return time.process_time()


def _bare(model: Any, keyframe: str) -> float:
    from admittance_bench.run import benchmark

    return benchmark.bare_mj_step_us(model, keyframe, BARE_STEPS)[1]


def _loop_rows(task: str, batch: int, rows: list[str], out: dict[str, float]) -> None:
    """``single`` / ``b64`` (or the press rows) of one loop: per-step CPU over bare mj_step."""
    from admittance_bench.run import benchmark
    from admittance_bench.run.compose import compose_config

    overrides = ["experiment=benchmark", "recorder=off", "seed=0"]
    if task != "full_stack":
        overrides.append(f"experiment.benchmark.task={task}")
    cfg = benchmark.stack_config(compose_config(overrides), True)
    model = benchmark.task_model(cfg)
    keyframe = benchmark.task_scene(cfg)[1]
    steps = benchmark.physics_steps(cfg)[0]
    prefix = "" if task == "full_stack" else "press_"
    if prefix + "b64" in rows:
        benchmark.batched_closed_loop_us_per_sim_step(cfg, 2)  # warm-up: the batched kernels
    _timed(benchmark, cfg)  # warm-up: imports, compiled kernels
    if prefix + "single" in rows:
        before = _bare(model, keyframe)
        cpu = _timed(benchmark, cfg)[1]
        after = _bare(model, keyframe)
        out[prefix + "single"] = 1e6 * cpu / steps / ((before + after) / 2)
        if task == "full_stack":
            out["bare"] = (before + after) / 2
    if prefix + "b64" in rows:
        before = _bare(model, keyframe)
        cpu_us = benchmark.batched_closed_loop_us_per_sim_step(cfg, batch)["cpu_us"]
        after = _bare(model, keyframe)
        out[prefix + "b64"] = cpu_us / ((before + after) / 2)


def _env_rows(task: str, env_steps: int, layers: bool, out: dict[str, float]) -> None:
    """One Gymnasium environment's step (and with ``layers`` its dm_env step and its physics
    step) over the ``mj_step`` calls it makes, timed on the same model from the same state."""
    import gymnasium
    import mujoco
    import numpy as np

    import admittance_bench.suite  # noqa: F401 (registers the ids)

    name = {"contact": "Contact-v0", "press3d": "Press3d-v0"}[task]
    env = gymnasium.make(f"admittance_bench/{name}", time_limit=1e6)
    env.reset(seed=0)
    dm = env.unwrapped.dm_env  # type: ignore[attr-defined]
    physics = dm.physics
    model, data = physics.model.ptr, physics.data.ptr
    n = int(dm._n_sub_steps)
    action = np.zeros(7)
    for _ in range(20):  # warm-up
        env.step(action)
    kind = mujoco.mjtState.mjSTATE_INTEGRATION
    state = np.empty(mujoco.mj_stateSize(model, kind))
    mujoco.mj_getState(model, data, state, kind)

    def bare() -> float:
        mujoco.mj_setState(model, data, state, kind)
        start = _cpu()
        for _ in range(env_steps * n):
            mujoco.mj_step(model, data)
        return _cpu() - start

    def timed(step: Any) -> float:
        mujoco.mj_setState(model, data, state, kind)
        start = _cpu()
        for _ in range(env_steps):
            step()
        return _cpu() - start

    ways = {f"{task}_env": lambda: env.step(action)}
    if layers:
        ways[f"{task}_env_dm"] = lambda: dm.step(action)
        ways[f"{task}_env_physics"] = lambda: physics.step(n)
    for key, step in ways.items():
        before = bare()
        cost = timed(step)
        after = bare()
        out[key] = cost / ((before + after) / 2)
    env.close()


def child(args: argparse.Namespace) -> None:
    _use_tree(Path(args.tree))
    out: dict[str, float] = {}
    rows = list(args.rows)
    if {"bare", "single", "b64"} & set(rows):
        _loop_rows("full_stack", args.batch, rows, out)
    if {"press_single", "press_b64"} & set(rows):
        _loop_rows("press3d", args.batch, rows, out)
    for task in ("contact", "press3d"):
        if f"{task}_env" in rows:
            _env_rows(task, args.env_steps, args.layers, out)
    print("AB-RESULT " + json.dumps(out))


# --- the parent: export the ref, alternate, tabulate -----------------------------------------


def _git(*argv: str) -> str:
    return subprocess.run(
        ["git", "-C", str(ROOT), *argv], check=True, capture_output=True, text=True
    ).stdout.strip()


def export_ref(ref: str) -> tuple[str, Path]:
    """(commit, folder holding the ref's files), exported once per commit."""
    try:
        commit = _git("rev-parse", "--verify", f"{ref}^{{commit}}")
    except subprocess.CalledProcessError:
        raise SystemExit(f"ab.py: --ref {ref!r} is not a commit of {ROOT}") from None
    folder = CACHE / commit
    if not (folder / ".exported").is_file():
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile() as archive:
            subprocess.run(["git", "-C", str(ROOT), "archive", commit], stdout=archive, check=True)
            archive.seek(0)
            with tarfile.open(fileobj=archive) as tar:
                tar.extractall(folder, filter="data")
        (folder / ".exported").write_text(commit + "\n")
    return commit, folder


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def ref_plugin(folder: Path) -> str:
    """The contact plugin library for the ref: this environment's if the source is the same,
    else the ref's source built with CMake (against this environment's mujoco)."""
    from admittance_bench.plugin import library_path

    source = "admittance_bench/plugin/compliant_env.c"
    if _sha(folder / source) == _sha(ROOT / source):
        return str(library_path())
    build = folder / "build-plugin"
    library = build / library_path().name
    if not library.is_file():
        python = f"-DPython_EXECUTABLE={sys.executable}"
        cmake = ["cmake", "-S", str(folder), "-B", str(build), python]
        subprocess.run(cmake, check=True, capture_output=True)
        subprocess.run(["cmake", "--build", str(build)], check=True, capture_output=True)
    return str(library)


def run_side(tree: Path, plugin: str | None, args: argparse.Namespace) -> dict[str, float]:
    env = dict(os.environ)
    env.pop("PYTHONPATH", None)
    if plugin is not None:
        env["ADMITTANCE_BENCH_PLUGIN"] = plugin
    argv = [sys.executable, str(Path(__file__).resolve()), "--child", "--tree", str(tree),
            "--batch", str(args.batch), "--env-steps", str(args.env_steps),
            "--rows", *args.rows]  # fmt: skip
    if args.layers:
        argv.append("--layers")
    done = subprocess.run(argv, env=env, capture_output=True, text=True, cwd=tree)
    for line in done.stdout.splitlines():
        if line.startswith("AB-RESULT "):
            return dict(json.loads(line[len("AB-RESULT ") :]))
    raise SystemExit(f"ab.py: the run in {tree} failed:\n{done.stderr[-3000:]}")


def table(results: dict[str, list[dict[str, float]]], names: dict[str, str], batch: int) -> str:
    keys = [k for k in LABELS if any(k in r for side in results.values() for r in side)]
    head = "| | " + " | ".join(names[s] for s in results) + " | current / ref |"
    lines = [head, "|---|" + "---:|" * (len(results) + 1)]
    for key in keys:
        cells, medians = [], []
        for side in results:
            values = [r[key] for r in results[side] if key in r]
            med = statistics.median(values)
            medians.append(med)
            unit = "" if key == "bare" else "×"
            spread = ", ".join(f"{v:.2f}" for v in values)
            cells.append(f"{med:.2f}{unit} ({spread})")
        quotient = f"{medians[0] / medians[1]:.2f}" if len(medians) == 2 else ""
        lines.append(
            f"| {LABELS[key].format(batch=batch)} | " + " | ".join(cells) + f" | {quotient} |"
        )
    return "\n".join(lines)


def host_line() -> str:
    """The host, its cores, Python, the load average and the time: the header of a timing table."""
    load = os.getloadavg()
    when = time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())
    return (f"{os.uname().nodename}, {os.cpu_count()} cores, Python {sys.version.split()[0]}; "
            f"load average {load[0]:.1f}; {when}")  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--ref", help="git ref to compare with (a branch, tag or commit)")
    parser.add_argument("--rounds", type=int, default=3, help="alternations (default 3)")
    parser.add_argument("--rows", nargs="+", default=list(ROWS), choices=ROWS, help="what to time")
    parser.add_argument("--batch", type=int, default=64, help="B of the batched rows")
    parser.add_argument("--env-steps", type=int, default=200, help="environment steps timed")
    parser.add_argument("--layers", action="store_true", help="also the dm_env and physics steps")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--tree", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        child(args)
        return
    if not args.ref:
        parser.error("--ref is required (e.g. --ref main)")
    if args.rounds < 1 or args.batch < 1 or args.env_steps < 1:
        parser.error("--rounds, --batch and --env-steps must be integers >= 1")
    commit, folder = export_ref(args.ref)
    plugin = ref_plugin(folder)
    head = _git("rev-parse", "--short", "HEAD") + ("+" if _git("status", "--porcelain") else "")
    sides = {"current": (ROOT, None), "ref": (folder, plugin)}
    names = {"current": f"current ({head})", "ref": f"{args.ref} ({commit[:7]})"}
    results: dict[str, list[dict[str, float]]] = {"current": [], "ref": []}
    for r in range(args.rounds):
        order = ["current", "ref"] if r % 2 == 0 else ["ref", "current"]
        for side in order:
            print(f"round {r + 1}/{args.rounds}: {names[side]}", file=sys.stderr, flush=True)
            results[side].append(run_side(*sides[side], args))
    print(host_line())
    print(f"python experiments/benchmark/ab.py {' '.join(sys.argv[1:])}")
    print(f"medians of {args.rounds} alternating rounds (each value in brackets), CPU time\n")
    print(table(results, names, args.batch))


if __name__ == "__main__":
    main()
