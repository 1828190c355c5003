"""``make bench``: time vsmlab's stiffness optimiser against a per-pose SLSQP baseline.

Sections (``--only`` picks some; all by default):

``per-pose``
    The same seeded random sample of 200 workspace poses (N = 201 grid, geometry A, solution all 1s) of
    ``3R^RR`` and ``4R^RR``: time per pose of the baseline (``bench/baseline.py``, one SLSQP problem per
    pose, 3 random starts) and of ``vsmlab.optimisation.stiffness_range`` on the whole batch divided by the
    batch size; their ratio; the largest ``ln det`` gaps (ours minus theirs for the maximum, theirs minus
    ours for the minimum; a gap below ``-GAP_TOL`` means vsmlab is worse than the baseline and is flagged).
``table``
    Wall time of ``stiffness_table`` (all designs, all solutions, N = 201) for geometries A and B and each
    preload space; the consistent table is checked against ``tests/data/table1_consistent.json``.
``scaling``
    ``workspace`` + ``stiffness_range`` of ``4R^RR`` at N = 101, 201, 401, 801: time against the number of
    poses, time per pose, and the fitted exponent of ``time ~ poses^k`` (k = 1 is linear growth).
``synthesis``
    ``vsmlab.synthesize`` on ``examples/pick-and-place.toml`` (issue 24) on a LocalCluster of 1 and of 2
    workers: the same 40 candidates (Optuna's RandomSampler, seed 0), evaluations per second of the loop
    alone, and the ratio (the issue's goal: 2 workers at least 1.6x the throughput of 1).

``control``
    Issue 23's goals, measured in one run: per pose, the certified ranges of ``k_d`` (direction 30 deg),
    ``lambda_min``, ``lambda_max`` and the anisotropy (``directional_range``) against the ``ln det`` range
    (``stiffness_range``) of the same poses (a seeded sample of the N = 201 workspace, geometry A, solution
    all 1s) of ``3R^RR``, ``4R^RR`` and ``2R^R^R``, without and with the load (0, -5), and the per-pose
    figures of the cost model (``vsmlab.analysis.certified.DIRECTIONAL_SECONDS_PER_POSE``) they give;
    ``vsmlab map 4R^RR --geometry 0.4,0.4,0.5`` of the four control quantities against ``--quantity sv``
    (subprocesses, one after another, each stopped after a timeout); Table 1 under (5, 0) with the geometric
    term against without it, and ``3R^RR`` and ``4R^RR`` with the noisy 30-sample measured spring
    (``examples/noisy_spring.csv``, monotone fit) against the paper's law (subprocesses with a timeout); and
    Table 1 as the two commands ``vsmlab table --geometry A`` and ``--geometry B``.

Timings are medians of repeats; expensive measurements stop repeating once their time budget is spent.
The full run writes ``bench/results.json`` atomically and prints a Markdown summary on stdout.  The summary
ends with this run beside earlier ones: ``bench/results_before.json`` (the code before the speed work) and
the output file's previous contents (the last run), when they exist; ``--compare FILE`` (repeatable) picks
other files, ``--no-compare`` none.
Nothing here asserts an absolute time: the issue's goals are printed for information only.  The exit status
is 1 when vsmlab ends below the baseline optimum at some pose (a correctness bug), 0 otherwise.
"""

from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import platform
import statistics
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

import vsmlab
from vsmlab.io import atomic_write
from vsmlab.model import DESIGN_IDS, PAPER_GEOMETRIES, design
from vsmlab.analysis import configure
from vsmlab.analysis import stiffness_table
from vsmlab.analysis import stiffness_range
from vsmlab.analysis import workspace

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
DEFAULT_OUTPUT = HERE / "results.json"
#: Results of the code before the speed work of issue 5, compared with by default.
BEFORE_RESULTS = HERE / "results_before.json"
REFERENCE_TABLE = ROOT / "tests" / "data" / "table1_consistent.json"
SECTIONS = ("per-pose", "table", "scaling", "loaded", "synthesis", "control")
#: A ``ln det`` gap below ``-GAP_TOL`` means vsmlab's optimum is worse than the baseline's.
GAP_TOL = 1e-6
PER_POSE_DESIGNS = ("3R^RR", "4R^RR")
SCALING_DESIGN = "4R^RR"
SPACES = ("consistent", "paper")
#: The goals of issue 5, printed beside the measurements (never asserted).
GOALS = {"table_consistent_both_s": 1.0, "per_pose_ratio": 1000.0}


sys.path.insert(0, str(HERE))  # bench/ is a folder of scripts, not a package
import baseline  # noqa: E402
import general_path  # noqa: E402

#: The loaded cases of issue 11: (label, design, solution, load, geometric term).
LOADED_CASES = (("3R^RR load (0, -5)", "3R^RR", (1, 1, 1), (0.0, -5.0), False),
                ("4R^RR load (0, -5)", "4R^RR", (1, 1, 1, 1), (0.0, -5.0), False),
                ("4R^RR load (0, -5), geometric term", "4R^RR", (1, 1, 1, 1), (0.0, -5.0), True))
#: The goals of issue 11, printed beside the measurements (never asserted).
GOALS_11 = {"table_loaded_both_s": 5.0, "per_pose_ratio": 1000.0, "geometric_over_loaded": 3.0,
            "five_legs_workspace_s": 10.0}

#: Issue 23: the designs and cases of the per-pose control ranges, the quantities (with their direction), the
#: map of the control quantities, and the goals (printed beside the measurements, never asserted).
CONTROL_DESIGNS = ("3R^RR", "4R^RR", "2R^R^R")
CONTROL_LOADS = (None, (0.0, -5.0))
CONTROL_QUANTITIES = (("kdir", 30.0), ("lambda-min", None), ("lambda-max", None), ("anisotropy", None))
#: The platform radius of the control section's platform rows (4R^RR, geometry A).
PLATFORM_RADIUS = 0.1
CONTROL_MAP = ("4R^RR", "0.4,0.4,0.5")
CONTROL_MAP_QUANTITIES = (("sv", ()), ("kdir-range", ("--direction", "30")), ("lambda-min-range", ()),
                          ("lambda-max-range", ()), ("anisotropy-range", ()))
GOALS_23 = {"control_over_lndet": 3.0, "control_map_over_sv": 5.0, "geometric_over_plain": 3.0,
            "measured_over_paper": 3.0, "table1_commands_s": 1.0}
NOISY_SPRING = ROOT / "examples" / "noisy_spring.csv"


# --------------------------------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------------------------------
def timed(fn, *, repeats: int, budget: float = math.inf):
    """Run ``fn`` up to ``repeats`` times; stop early when another run would exceed ``budget`` seconds.

    Returns
    -------
    median : float
        Median wall time in seconds.
    times : list of float
        All wall times.
    cpu : float
        Median CPU time in seconds of this process and of the worker processes it forked and joined meanwhile
        (a table's pool, which forks on its exact path too since c4935ba); less sensitive than wall
        time to other jobs on a shared machine; it sums over threads if NumPy's BLAS uses several.
    result
        What the last call returned.
    """
    times, cpus, result = [], [], None
    for _ in range(max(1, int(repeats))):
        c0, t0 = _cpu_with_children(), time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
        cpus.append(_cpu_with_children() - c0)
        if sum(times) + times[-1] > budget:
            break
    return statistics.median(times), times, statistics.median(cpus), result


def _children_cpu() -> float:
    """CPU seconds (user and system) of this process's reaped child processes."""
    ru = resource.getrusage(resource.RUSAGE_CHILDREN)
    return ru.ru_utime + ru.ru_stime


def _cpu_with_children() -> float:
    """CPU seconds of this process and of its reaped child processes."""
    return time.process_time() + _children_cpu()


def _clean(obj):
    """JSON-safe copy: NaN and infinities become None, NumPy scalars become Python numbers."""
    if isinstance(obj, dict):
        return {str(k): _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _clean(obj.tolist())
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def _git(*args):
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def machine_info() -> dict:
    """Machine, interpreter and library versions, date and commit of this run."""
    import scipy

    try:
        affinity = len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        affinity = os.cpu_count()
    status = _git("status", "--porcelain", "--untracked-files=no", "--", "src")
    return {
        "date": _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
        "cpu_count": os.cpu_count(),
        "cpus_available": affinity,
        "load_average_start": list(os.getloadavg()) if hasattr(os, "getloadavg") else None,
        "platform": platform.platform(),
        "processor": platform.processor() or platform.machine(),
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "vsmlab": vsmlab.__version__,
        "git_commit": _git("rev-parse", "HEAD"),
        "src_modified": None if status is None else bool(status),
        "thread_env": {k: os.environ[k] for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")
                       if k in os.environ},
    }


# --------------------------------------------------------------------------------------------------
# sections
# --------------------------------------------------------------------------------------------------
def per_pose_section(cfg: dict, log) -> dict:
    """Baseline vs vsmlab on the same sample of poses of every design in ``PER_POSE_DESIGNS``."""
    r, l, e = PAPER_GEOMETRIES["A"]
    out = {"geometry": "A", "resolution": cfg["pp_resolution"], "poses": cfg["poses"], "seed": cfg["seed"],
           "starts": cfg["starts"], "gap_tol": GAP_TOL, "designs": {}}
    for did in PER_POSE_DESIGNS:
        mech = design(did, r=r, l=l, e=e)
        sol = (1,) * mech.n_legs
        ws = workspace(mech, sol, cfg["pp_resolution"])
        n = min(cfg["poses"], ws.n_points)
        idx = np.sort(np.random.default_rng(cfg["seed"]).choice(ws.n_points, size=n, replace=False))
        conf = configure(mech, ws.points[idx], sol)
        log(f"per-pose {did}: vsmlab on {n} poses")
        ours_t, ours_all, ours_c, ours = timed(lambda: stiffness_range(conf), repeats=max(cfg["repeats"], 5),
                                               budget=10.0)
        full_t, full_all, full_c, _ = timed(lambda: stiffness_range(ws.config), repeats=cfg["repeats"], budget=10.0)
        log(f"per-pose {did}: baseline SLSQP on {n} poses ({cfg['baseline_repeats']}x)")
        base_t, base_times, base_c, base = timed(
            lambda: baseline.baseline_range(conf, starts=cfg["starts"], seed=cfg["seed"]),
            repeats=cfg["baseline_repeats"])
        gap_max = ours.maximum.lndet - base.lndet_max  # ours minus theirs
        gap_min = base.lndet_min - ours.minimum.lndet  # theirs minus ours
        both = np.concatenate([gap_max, gap_min])
        out["designs"][did] = {
            "solution": list(sol),
            "workspace_points": ws.n_points,
            "poses": n,
            "ours_batch_seconds": ours_t,
            "ours_batch_seconds_all": ours_all,
            "ours_per_pose_s": ours_t / n,
            "ours_per_pose_cpu_s": ours_c / n,
            "ours_full_workspace_points": ws.n_points,
            "ours_full_workspace_seconds": full_t,
            "ours_full_workspace_per_pose_s": full_t / ws.n_points,
            "ours_full_workspace_per_pose_cpu_s": full_c / ws.n_points,
            "baseline_seconds": base_t,
            "baseline_seconds_all": base_times,
            "baseline_per_pose_s": base_t / n,
            "baseline_per_pose_cpu_s": base_c / n,
            "ratio": base_t / ours_t,
            "ratio_cpu": base_c / ours_c if ours_c > 0 else None,
            "ratio_full_workspace": (base_t / n) / (full_t / ws.n_points),
            "gap_max": {"worst": float(np.nanmin(gap_max)), "largest": float(np.nanmax(gap_max)),
                        "poses_ours_worse": int(np.sum(gap_max < -GAP_TOL)),
                        "poses_baseline_worse": int(np.sum(gap_max > GAP_TOL))},
            "gap_min": {"worst": float(np.nanmin(gap_min)), "largest": float(np.nanmax(gap_min)),
                        "poses_ours_worse": int(np.sum(gap_min < -GAP_TOL)),
                        "poses_baseline_worse": int(np.sum(gap_min > GAP_TOL))},
            "worst_gap": float(np.nanmin(both)),
            "flag": bool(np.nanmin(both) < -GAP_TOL),
            "baseline_unsolved_poses": int(np.sum(~np.isfinite(base.lndet_max) | ~np.isfinite(base.lndet_min))),
            "baseline_failed_starts": int(np.sum(base.failed_starts)),
            "baseline_max_violation": float(np.nanmax(base.violation)) if np.any(np.isfinite(base.violation))
            else None,
            "mean_sv_ours": float(np.nanmean(ours.sv)),
            "mean_sv_baseline": float(np.nanmean(base.sv)),
        }
    return out


def _reference_wssm():
    if not REFERENCE_TABLE.exists():
        return {}
    data = json.loads(REFERENCE_TABLE.read_text())
    ref = {}
    for g in data.get("geometries", []):
        for row in g["rows"]:
            ref[(g["name"], row["design"], tuple(row["solution"]))] = row["wssm"]
    return ref


def table_section(cfg: dict, log) -> dict:
    """Wall time of whole tables, both paper geometries, for each preload space."""
    ref = _reference_wssm() if cfg["table_resolution"] == 201 else {}
    out = {"resolution": cfg["table_resolution"], "designs": list(DESIGN_IDS), "spaces": {}}
    for space in SPACES:
        entry = {"geometries": {}}
        for gname, (r, l, e) in PAPER_GEOMETRIES.items():
            log(f"table {space} geometry {gname}")
            med, times, cpu, tab = timed(
                lambda: stiffness_table(DESIGN_IDS, r=r, l=l, e=e, resolution=cfg["table_resolution"], space=space),
                repeats=cfg["repeats"], budget=cfg["table_budget"])
            rows = [row.as_dict() for row in tab.rows]
            poses = int(sum(row.points for row in tab.rows))
            g = {"seconds": med, "seconds_all": times, "cpu_seconds": cpu, "cells": len(rows), "poses": poses,
                 "per_pose_s": med / poses if poses else None, "rows": rows}
            if space == "consistent" and ref:
                diffs = [abs(row.wssm - ref[(gname, row.design, row.solution)]) for row in tab.rows
                         if row.wssm is not None and (gname, row.design, row.solution) in ref]
                g["max_abs_diff_vs_reference"] = max(diffs) if diffs else None
                g["reference_cells_compared"] = len(diffs)
            entry["geometries"][gname] = g
        entry["both_seconds"] = sum(g["seconds"] for g in entry["geometries"].values())
        entry["both_cpu_seconds"] = sum(g["cpu_seconds"] for g in entry["geometries"].values())
        out["spaces"][space] = entry
    return out


def _difference(a, b):
    """``a - b`` per pose, 0 where both are the same value (both ``-inf``: the geometric term's minimum, which both
    paths found unbounded), NaN where either is NaN (an infeasible pose); without NumPy's warning for ``inf - inf``."""
    with np.errstate(invalid="ignore"):
        return np.where(a == b, 0.0, a - b)


def _extreme(fn, x):
    """``fn`` (``np.min`` or ``np.max``) over the entries of ``x`` that are not NaN, as a float (an infinity is a
    difference: one path found the minimum unbounded, the other not); None where every entry is NaN."""
    x = x[~np.isnan(x)]
    return float(fn(x)) if x.size else None


def loaded_section(cfg: dict, log) -> dict:
    """Issue 11: the certified optimiser under a load against the old general path (one SLSQP per pose)."""
    r, l, e = PAPER_GEOMETRIES["A"]
    out = {"cases": {}, "poses": cfg["loaded_poses"]}
    for label, did, sol, load, geometric in LOADED_CASES:
        mech = design(did, r=r, l=l, e=e)
        ws = workspace(mech, sol, 201)
        n = min(cfg["loaded_poses"], ws.n_points)
        idx = np.sort(np.random.default_rng(cfg["seed"]).choice(ws.n_points, size=n, replace=False))
        conf = configure(mech, ws.points[idx], sol)
        log(f"loaded {label}: vsmlab on {n} poses and the workspace")
        ours_t, _, ours_c, ours = timed(lambda: stiffness_range(conf, load=load, geometric=geometric),
                                        repeats=cfg["repeats"], budget=20.0)
        full_t, _, full_c, full = timed(lambda: stiffness_range(ws.config, load=load, geometric=geometric),
                                        repeats=1)
        log(f"loaded {label}: the old general path on {n} poses")
        base_t, _, base_c, base = timed(lambda: general_path.general_path(conf, load=load, geometric=geometric),
                                        repeats=1)
        feas, bmin, bmax = base
        gap_max = _difference(ours.maximum.lndet, bmax)
        gap_min = _difference(bmin, ours.minimum.lndet)
        out["cases"][label] = {
            "design": did, "solution": list(sol), "load": list(load), "geometric": geometric, "poses": n,
            "ours_per_pose_s": ours_t / n, "ours_per_pose_cpu_s": ours_c / n,
            "ours_workspace_points": ws.n_points, "ours_workspace_seconds": full_t,
            "ours_workspace_per_pose_s": full_t / ws.n_points,
            "baseline_per_pose_s": base_t / n, "baseline_per_pose_cpu_s": base_c / n,
            "ratio": base_t / ours_t, "ratio_workspace": (base_t / n) / (full_t / ws.n_points),
            "certified": float(np.mean(full.certified)), "worst_gap": float(np.nanmax(full.gap)),
            # ours minus the old path: >= -gap means ours is at least as good (the old path is local)
            "max_ours_minus_old": _extreme(np.min, gap_max), "max_old_minus_ours_best": _extreme(np.max, gap_max),
            "min_old_minus_ours": _extreme(np.min, gap_min),
            "old_path_beats_certificate": int(np.sum((bmax > ours.maximum.bound + 1e-9) |
                                                     (bmin < ours.minimum.bound - 1e-9))),
        }
    # a 5-leg mechanism, 3-D preload space, its whole workspace at N = 101
    from vsmlab import SEA, Leg, Mechanism, Passive, symmetric_bases
    five = Mechanism(tuple(Leg(tuple(b), 0.4, 0.4, SEA(), Passive()) for b in symmetric_bases(5, 0.5)), "5R^RR")
    ws = workspace(five, (1,) * 5, 101)
    log(f"loaded: 5R^RR whole workspace at N = 101 ({ws.n_points} poses)")
    t5, _, c5, r5 = timed(lambda: stiffness_range(ws.config), repeats=1)
    out["five_legs"] = {"poses": ws.n_points, "seconds": t5, "cpu_seconds": c5, "certified": float(np.mean(r5.certified)),
                        "worst_gap": float(np.nanmax(r5.gap))}
    # Table 1 under the load (0, -5), both geometries, at the resolution given (N = 201 takes minutes)
    tabs = {}
    for gname, (rr, ll, ee) in PAPER_GEOMETRIES.items():
        log(f"loaded: Table 1 under (0, -5), geometry {gname}, N = {cfg['loaded_table_resolution']}")
        tt, _, tc, tab = timed(lambda: stiffness_table(DESIGN_IDS, r=rr, l=ll, e=ee, load=(0.0, -5.0),
                                                       resolution=cfg["loaded_table_resolution"]), repeats=1)
        tabs[gname] = {"seconds": tt, "cpu_seconds": tc, "poses": int(sum(row.points + row.infeasible for row in tab.rows)),
                       "infeasible": int(sum(row.infeasible for row in tab.rows)),
                       "worst_gap": max(row.gap for row in tab.rows)}
    out["table"] = {"resolution": cfg["loaded_table_resolution"], "geometries": tabs,
                    "both_seconds": sum(t["seconds"] for t in tabs.values())}
    return out


def scaling_section(cfg: dict, log) -> dict:
    """``workspace`` + ``stiffness_range`` of one design against the grid resolution."""
    r, l, e = PAPER_GEOMETRIES["A"]
    mech = design(SCALING_DESIGN, r=r, l=l, e=e)
    sol = (1,) * mech.n_legs
    rows = []
    for res in cfg["scaling_resolutions"]:
        log(f"scaling {SCALING_DESIGN} N={res}")
        parts = []

        def run():
            t0 = time.perf_counter()
            ws = workspace(mech, sol, res)
            t1 = time.perf_counter()
            stiffness_range(ws.config)
            parts.append((t1 - t0, time.perf_counter() - t1))
            return ws.n_points

        med, times, cpu, n = timed(run, repeats=cfg["repeats"], budget=cfg["scaling_budget"])
        rows.append({"resolution": res, "poses": n, "seconds": med, "seconds_all": times, "cpu_seconds": cpu,
                     "workspace_seconds": statistics.median(p[0] for p in parts),
                     "stiffness_range_seconds": statistics.median(p[1] for p in parts),
                     "per_pose_s": med / n if n else None})
    ok = [row for row in rows if row["poses"]]
    fit = last2 = None
    if len(ok) >= 2:
        fit = float(np.polyfit(np.log([row["poses"] for row in ok]), np.log([row["seconds"] for row in ok]), 1)[0])
        a, b = ok[-2], ok[-1]
        last2 = float(math.log(b["seconds"] / a["seconds"]) / math.log(b["poses"] / a["poses"]))
    return {"design": SCALING_DESIGN, "geometry": "A", "solution": list(sol), "rows": rows,
            "exponent_fit": fit, "exponent_last_two": last2}


def _vsmlab_command(args, timeout: float) -> dict:
    """Wall time of ``vsmlab ARGS`` as a subprocess (this Python, this vsmlab), stopped after ``timeout`` s.

    Returns ``{"seconds": s, "cpu_seconds": c, "timed_out": bool, "status": int or None, "stderr": last line}``
    with ``c`` the CPU time of the command and its worker processes (steadier than wall time on a shared
    machine); a run stopped by the timeout has ``seconds`` = the timeout (the time is then "more than" it).
    """
    env = dict(os.environ)
    env.pop("VSMLAB_SLOW_SECONDS", None)
    # a user's command reads the byte code its first run wrote; with PYTHONDONTWRITEBYTECODE set (as in some
    # sandboxes) every run would compile each module edited since the last .pyc again (some 5 ms a module)
    env.pop("PYTHONDONTWRITEBYTECODE", None)
    cmd = [sys.executable, "-m", "vsmlab.cli", *[str(a) for a in args]]

    c0, t0 = _children_cpu(), time.perf_counter()
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"seconds": float(timeout), "cpu_seconds": None, "timed_out": True, "status": None, "stderr": ""}
    seconds = time.perf_counter() - t0
    err = done.stderr.strip().splitlines()
    return {"seconds": seconds, "cpu_seconds": _children_cpu() - c0, "timed_out": False, "status": done.returncode,
            "stderr": err[-1] if err else ""}


def _sample(mech, sol, n: int, seed: int):
    """A seeded sample of ``n`` poses of the N = 201 workspace of one solution, as a configuration."""
    ws = workspace(mech, sol, 201)
    n = min(n, ws.n_points)
    idx = np.sort(np.random.default_rng(seed).choice(ws.n_points, size=n, replace=False))
    return configure(mech, ws.points[idx], sol)


def _measured_files(folder: Path) -> dict:
    """Mechanism files of ``3R^RR`` and ``4R^RR`` (geometry A) with the paper's law and with the noisy measured
    spring (a monotone fit of its 30 samples), written to ``folder``: ``{label: (paper file, measured file)}``."""
    from vsmlab.model import symmetric_bases
    r, l, e = PAPER_GEOMETRIES["A"]
    laws = {"paper": '[springs.law]\nkind = "sine-cubic"\na = 5.0\nb = 1.0\ngamma_max = 3.141592653589793\n',
            "measured": f'[springs.law]\nkind = "measured"\ncsv = "{NOISY_SPRING.as_posix()}"\nfit = "monotone"\n'}
    out = {}
    for did, legs in (("3R^RR", 3), ("4R^RR", 4)):
        files = []
        for kind, law in laws.items():
            text = f'name = "{did} ({kind} spring)"\nspring = "law"\n\n{law}'
            for b in symmetric_bases(legs, e):
                text += (f'\n[[legs]]\nbase = [{float(b[0])!r}, {float(b[1])!r}]\nr = {r}\nl = {l}\n'
                         'base_joint = "sea"\nelbow_joint = "passive"\n')
            path = folder / f"{did.replace('^', 'h')}-{kind}.toml"
            path.write_text(text)
            files.append(path)
        out[did] = tuple(files)
    return out


def control_section(cfg: dict, log) -> dict:
    """Issue 23: the control ranges per pose against ``ln det``, the control maps against ``sv``, the geometric
    term and a measured spring against the paper's case, and Table 1 as two commands."""
    from vsmlab.analysis import directional_range
    from vsmlab.analysis.certified import control_dimension
    import tempfile

    r, l, e = PAPER_GEOMETRIES["A"]
    out = {"poses": cfg["control_poses"], "seed": cfg["seed"], "per_pose": {}, "timeout": cfg["control_timeout"]}
    # per pose: the four control ranges against the ln det range of the same poses and case
    for did in CONTROL_DESIGNS:
        mech = design(did, r=r, l=l, e=e)
        conf = _sample(mech, (1,) * mech.n_legs, cfg["control_poses"], cfg["seed"])
        n = conf.n_poses
        warm = conf.subset(np.arange(min(2, n)))
        for load in CONTROL_LOADS:
            label = f"{did}" + (f" load ({load[0]:g}, {load[1]:g})" if load else "")
            log(f"control per pose {label}: ln det and the four control ranges on {n} poses")
            stiffness_range(warm, load=load)  # compiled kernels and tables loaded first, not timed
            for q, direction in CONTROL_QUANTITIES:
                directional_range(warm, q, direction=direction, load=load)
            # rounds of ln det and then every quantity, each ratio within its round, the medians over the rounds:
            # a shared machine's slow spell of some seconds then slows a round's ln det and its quantities alike,
            # where timing ln det's repeats before the quantities' had put it on one side of the ratio only (at
            # b16bef8 and 296e188 the same code's ratios moved by up to 1.7x between two runs)
            rounds = {"lndet": []}
            results = {}
            for _ in range(max(1, int(cfg["repeats"]))):
                _, lt_k, lc_k, _ = timed(lambda: stiffness_range(conf, load=load), repeats=1)
                rounds["lndet"].append((lt_k[0], lc_k))
                for q, direction in CONTROL_QUANTITIES:
                    _, qt_k, qc_k, results[q] = timed(
                        lambda: directional_range(conf, q, direction=direction, load=load), repeats=1)
                    rounds.setdefault(q, []).append((qt_k[0], qc_k))
                if sum(t for v in rounds.values() for t, _ in v) > 10.0 * (len(CONTROL_QUANTITIES) + 1):
                    break
            med = statistics.median
            lt, lc = med(t for t, _ in rounds["lndet"]), med(c for _, c in rounds["lndet"])
            case = {"design": did, "load": list(load) if load else None, "poses": n, "m": control_dimension(mech),
                    "lndet_per_pose_s": lt / n, "lndet_per_pose_cpu_s": lc / n, "rounds": len(rounds["lndet"]),
                    "quantities": {}}
            for q, _ in CONTROL_QUANTITIES:
                pairs = list(zip(rounds["lndet"], rounds[q]))
                res = results[q]
                case["quantities"][q] = {
                    "per_pose_s": med(t for t, _ in rounds[q]) / n, "per_pose_cpu_s": med(c for _, c in rounds[q]) / n,
                    "ratio": med(qt / l_t for (l_t, _), (qt, _) in pairs),
                    "ratio_cpu": med(qc / l_c for (_, l_c), (_, qc) in pairs) if all(l_c > 0 for (_, l_c), _ in pairs)
                    else None,
                    "certified": float(np.mean(res.certified[res.feasible])) if np.any(res.feasible) else None}
            out["per_pose"][label] = case
    # a platform's control ranges (SPEC section 12; not among the goals, so apart from the cases above and
    # from the cost model's calibration): 4R^RR at geometry A with a platform of radius 0.1, a 1-D control space
    mech = design("4R^RR", r=r, l=l, e=e, platform=PLATFORM_RADIUS)
    ws = workspace(mech, (1, 1, 1, 1), 201)
    idx = np.sort(np.random.default_rng(cfg["seed"]).choice(ws.n_points, size=min(cfg["control_poses"], ws.n_points),
                                                            replace=False))
    conf = ws.config.subset(idx)
    n = conf.n_poses
    out["platform_per_pose"] = {}
    for load in CONTROL_LOADS:
        label = f"4R^RR, platform {PLATFORM_RADIUS:g}" + (f", load ({load[0]:g}, {load[1]:g})" if load else "")
        log(f"control per pose {label}: ln det and the four control ranges on {n} poses")
        stiffness_range(conf.subset(np.arange(2)), load=load)
        lt = timed(lambda: stiffness_range(conf, load=load), repeats=cfg["repeats"])[0]
        case = {"poses": n, "m": control_dimension(mech), "lndet_per_pose_s": lt / n, "quantities": {}}
        for q, direction in CONTROL_QUANTITIES:
            t_q, _, _, res = timed(lambda: directional_range(conf, q, direction=direction, load=load), repeats=1)
            case["quantities"][q] = {"per_pose_s": t_q / n, "ratio": t_q / lt,
                                     "certified": float(np.mean(res.certified[res.feasible]))}
        out["platform_per_pose"][label] = case
    # the cost model's figures, from the cases above, in CPU time (a quiet machine's wall time for this one-core
    # work; steadier than the wall time of a shared one): per quantity and control dimension, the slowest
    # design without a load; each quantity's load factor, the largest over the designs of loaded / unloaded
    calib = {q: {} for q, _ in CONTROL_QUANTITIES}
    factors = {q: [] for q, _ in CONTROL_QUANTITIES}
    cases = list(out["per_pose"].values())
    for c in cases:
        for q, v in c["quantities"].items():
            if c["load"] is None:
                calib[q][str(c["m"])] = max(calib[q].get(str(c["m"]), 0.0), v["per_pose_cpu_s"])
            else:
                plain = next(p for p in cases if p["design"] == c["design"] and p["load"] is None)
                factors[q].append(v["per_pose_cpu_s"] / plain["quantities"][q]["per_pose_cpu_s"])
    # the load factor per quantity: the largest over the designs (DIRECTIONAL_LOAD_FACTOR, on the high side, as the
    # per-pose figures are the slowest design's: an estimate never hides a slow run)
    per_q = {q: float(np.max(f)) for q, f in factors.items() if f}
    out["calibration"] = {"directional_seconds_per_pose": calib, "load_factor_by_quantity": per_q,
                          "load_factor": max(per_q.values()) if per_q else None}
    # the control maps of 4R^RR at geometry B on the default grid (quick: fewer cells), one after another
    did, geometry = CONTROL_MAP
    out["maps"] = {"design": did, "geometry": geometry, "cells": cfg["control_map_cells"], "rows": {}}
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for q, extra in CONTROL_MAP_QUANTITIES:
            log(f"control map {did} --geometry {geometry} --quantity {q} (timeout {cfg['control_timeout']:g} s)")
            args = ["map", did, "--geometry", geometry, "--quantity", q, *extra, "--output", tmp / "map.png"]
            if cfg["control_map_cells"] is not None:
                args += ["--cells", cfg["control_map_cells"]]
            out["maps"]["rows"][q] = _vsmlab_command(args, cfg["control_timeout"])
        # Table 1 under (5, 0) with and without the geometric term, both geometries
        res = cfg["control_table_resolution"]
        out["geometric"] = {"resolution": res, "rows": {}}
        for gname, (rr, ll, ee) in PAPER_GEOMETRIES.items():
            for geo in (False, True):
                key = f"{gname} load (5, 0)" + (" geometric term" if geo else "")
                log(f"control: Table 1 {key}, N = {res} (timeout {cfg['control_timeout']:g} s)")
                args = ["table", "--geometry", f"{rr},{ll},{ee}", "--load", "5,0", "--resolution", res,
                        "--format", "json", *(["--geometric-stiffness"] if geo else [])]
                out["geometric"]["rows"][key] = _vsmlab_command(args, cfg["control_timeout"])
        # 3R^RR and 4R^RR with the noisy measured spring against the paper's law (mechanism files)
        files = _measured_files(tmp)
        out["measured"] = {"resolution": res, "spring": str(NOISY_SPRING.relative_to(ROOT)), "rows": {}}
        for did, (paper_file, measured_file) in files.items():
            for kind, path in (("paper", paper_file), ("measured", measured_file)):
                log(f"control: table of {did} with the {kind} spring, N = {res} (timeout {cfg['control_timeout']:g} s)")
                out["measured"]["rows"][f"{did} {kind}"] = _vsmlab_command(
                    ["table", "--mechanism", path, "--resolution", res, "--format", "json"], cfg["control_timeout"])
    # Table 1 as the two commands, one after another
    log("control: Table 1 as two commands (vsmlab table --geometry A, then B)")
    runs = []
    for _ in range(cfg["repeats"]):
        pair = [_vsmlab_command(["table", "--geometry", ",".join(f"{v:g}" for v in PAPER_GEOMETRIES[g])], 120.0)
                for g in ("A", "B")]
        runs.append({"A": pair[0]["seconds"], "B": pair[1]["seconds"], "both": pair[0]["seconds"] + pair[1]["seconds"],
                     "both_cpu": (pair[0]["cpu_seconds"] or 0.0) + (pair[1]["cpu_seconds"] or 0.0)})
    both = statistics.median(run["both"] for run in runs)
    out["table1_commands"] = {"runs": runs, "both_seconds": both,
                              "both_cpu_seconds": statistics.median(run["both_cpu"] for run in runs)}
    return out


def _more_than(row) -> str:
    """A subprocess's wall time (CPU time), ``> T s`` where the timeout stopped it, ``failed`` where it failed."""
    if row["timed_out"]:
        return f"> {fmt_time(row['seconds'])}"
    if row["status"]:
        return f"failed ({row['stderr'][:60]})"
    return f"{fmt_time(row['seconds'])} ({fmt_time(row.get('cpu_seconds'))} CPU)"


def _over(a, b):
    """``a / b`` of two subprocess rows, wall (CPU), as text: ``> x`` where ``a`` timed out (against its
    timeout), ``-`` where either failed; and the wall ratio."""
    if a["status"] or b["status"] or b["timed_out"]:
        return "-", None
    q = a["seconds"] / b["seconds"]
    if a["timed_out"]:
        return f"> {q:.3g}x", q
    cpu = (f" ({a['cpu_seconds'] / b['cpu_seconds']:.3g}x CPU)" if a.get("cpu_seconds") and b.get("cpu_seconds")
           else "")
    return f"{q:.3g}x{cpu}", q


def _control_lines(results: dict) -> list:
    ct = results.get("control")
    if not ct:
        return []
    goal = GOALS_23
    lines = [f"## Control quantities, the geometric term, measured springs (issue 23)", "",
             f"Per pose: {ct['poses']} seeded poses of the N = 201 workspace (geometry A, solution all 1s); the "
             "ratio is the control range's time over the ln det range's on the same poses and case, wall time "
             f"and CPU time (goal <= {goal['control_over_lndet']:g}x): the median over rounds of ln det and then "
             "the four ranges, each ratio within its round; the times are the rounds' medians.", "",
             "| design, case | m | ln det / pose | " + " | ".join(f"{q} / pose (ratio)" for q, _ in CONTROL_QUANTITIES)
             + " |", "|---|---|---|" + "---|" * len(CONTROL_QUANTITIES)]
    worst = 0.0
    for label, c in ct["per_pose"].items():
        cells = []
        for q, _ in CONTROL_QUANTITIES:
            v = c["quantities"][q]
            worst = max(worst, v["ratio"])
            cert = "" if v["certified"] in (None, 1.0) else f", {100 * v['certified']:.0f}% certified"
            cpu = f"; {_ratio(v['ratio_cpu'])} CPU" if v.get("ratio_cpu") else ""
            cells.append(f"{fmt_time(v['per_pose_s'])} ({_ratio(v['ratio'])}{cpu}{cert})")
        lines.append(f"| {label} | {c['m']} | {fmt_time(c['lndet_per_pose_s'])} | " + " | ".join(cells) + " |")
    plat = ct.get("platform_per_pose", {})
    if plat:
        lines += ["", "A platform's control ranges (uncompiled branch and bound, SPEC section 12; information, no goal), "
                      "per pose against its ln det range on the same poses (one run each after the ln det repeats):",
                  "", "| case | m | ln det / pose | " + " | ".join(f"{q} / pose (ratio)" for q, _ in CONTROL_QUANTITIES)
                  + " |", "|---|---|---|" + "---|" * len(CONTROL_QUANTITIES)]
        for label, c in plat.items():
            cells = []
            for q, _ in CONTROL_QUANTITIES:
                v = c["quantities"][q]
                cert = "" if v["certified"] == 1.0 else f", {100 * v['certified']:.0f}% certified"
                cells.append(f"{fmt_time(v['per_pose_s'])} ({_ratio(v['ratio'])}{cert})")
            lines.append(f"| {label} ({c['poses']} poses) | {c['m']} | {fmt_time(c['lndet_per_pose_s'])} | "
                         + " | ".join(cells) + " |")
    cal = ct["calibration"]
    lines += ["", f"- largest ratio {_ratio(worst)} (goal <= {goal['control_over_lndet']:g}x: "
                  f"{'met' if worst <= goal['control_over_lndet'] else 'NOT met'})",
              "- cost model figures measured here (CPU s per pose: `DIRECTIONAL_SECONDS_PER_POSE` by control dimension m, without a "
              "load; `DIRECTIONAL_LOAD_FACTOR`): " + "; ".join(
                  f"{q}: " + ", ".join(f"m={m} {v:.2g} s" for m, v in sorted(per.items()))
                  for q, per in cal["directional_seconds_per_pose"].items())
              + (f"; load factors (the largest over the designs) "
                 + ", ".join(f"{q} {v:.2g}" for q, v in cal.get("load_factor_by_quantity", {}).items())
                 if cal["load_factor"] else ""), ""]
    mp = ct["maps"]
    cells = "the default grid" if mp["cells"] is None else f"{mp['cells']} cells"
    sv = mp["rows"]["sv"]
    lines += [f"`vsmlab map {mp['design']} --geometry {mp['geometry']}` on {cells}, subprocesses one after another "
              f"(timeout {fmt_time(ct['timeout'])}; goal: each at most {goal['control_map_over_sv']:g}x `--quantity sv`):",
              "", "| quantity | time | against sv |", "|---|---|---|"]
    for q, row in mp["rows"].items():
        text, ratio = _over(row, sv)
        ok = "" if q == "sv" or ratio is None else (" (met)" if ratio <= goal["control_map_over_sv"] and
                                                      not row["timed_out"] else " (NOT met)")
        lines.append(f"| {q} | {_more_than(row)} | {text if q != 'sv' else '1x'}{ok} |")
    geo = ct["geometric"]
    lines += ["", f"Table 1 under (5, 0), N = {geo['resolution']}, subprocesses (goal: with the geometric term at most "
                  f"{goal['geometric_over_plain']:g}x without):", "",
              "| geometry | without | with the geometric term | ratio |", "|---|---|---|---|"]
    for gname in PAPER_GEOMETRIES:
        a = geo["rows"][f"{gname} load (5, 0) geometric term"]
        b = geo["rows"][f"{gname} load (5, 0)"]
        lines.append(f"| {gname} | {_more_than(b)} | {_more_than(a)} | {_over(a, b)[0]} |")
    ms = ct["measured"]
    lines += ["", f"Tables at N = {ms['resolution']} of the paper's designs with the noisy measured spring "
                  f"(`{ms['spring']}`, monotone fit) against the paper's law, subprocesses (goal at most "
                  f"{goal['measured_over_paper']:g}x):", "",
              "| design | paper's law | measured spring | ratio |", "|---|---|---|---|"]
    for did in ("3R^RR", "4R^RR"):
        a, b = ms["rows"][f"{did} measured"], ms["rows"][f"{did} paper"]
        lines.append(f"| {did} | {_more_than(b)} | {_more_than(a)} | {_over(a, b)[0]} |")
    t1 = ct["table1_commands"]
    lines += ["", f"Table 1 as two commands (`vsmlab table --geometry A`, then `B`): {fmt_time(t1['both_seconds'])} "
                  f"together ({fmt_time(t1.get('both_cpu_seconds'))} CPU), median of {len(t1['runs'])} (" + ", ".join(
                      f"A {fmt_time(run['A'])} + B {fmt_time(run['B'])}" for run in t1["runs"])
              + f"); goal about {goal['table1_commands_s']:g} s: "
              + ("met" if t1["both_seconds"] <= 1.25 * goal["table1_commands_s"] else "NOT met"), ""]
    return lines


SYNTHESIS_TASK = ROOT / "examples" / "pick-and-place.toml"
#: The goal of issue 24: two Dask workers at least this many times the throughput of one.
GOAL_24_SPEED_UP = 1.6


def synthesis_section(cfg: dict, log) -> dict:
    """Throughput of the synthesis loop on 1 and 2 Dask workers: the same candidates (a seeded random sample)."""
    try:
        import optuna
        import distributed  # noqa: F401
    except ImportError as exc:
        log(f"synthesis: skipped ({exc.name} is not installed: the synthesis and sweep extras)")
        return {"skipped": f"{exc.name} missing"}
    from vsmlab.synthesis import load_task, synthesize
    task = load_task(SYNTHESIS_TASK)
    out = {"task": str(SYNTHESIS_TASK.relative_to(ROOT)), "evaluations": cfg["synthesis_evaluations"], "runs": {}}
    for workers in (1, 2):
        log(f"synthesis on {workers} worker(s), {cfg['synthesis_evaluations']} evaluations")
        res = synthesize(task, evaluations=cfg["synthesis_evaluations"], n_workers=workers, baseline=False,
                         sampler=optuna.samplers.RandomSampler(seed=0))
        n = res.computed - res.probed
        out["runs"][str(workers)] = {"loop_evaluations": n, "loop_seconds": res.loop_seconds,
                                     "per_second": n / res.loop_seconds, "total_seconds": res.seconds,
                                     "evaluation_seconds": sum(e.seconds for e in res.evaluations[res.probed:])}
    one, two = out["runs"]["1"]["per_second"], out["runs"]["2"]["per_second"]
    out["speed_up"] = two / one
    return out


def _synthesis_lines(results: dict) -> list:
    sy = results.get("synthesis")
    if not sy or "runs" not in sy:
        return []
    lines = [f"## Synthesis throughput ({sy['task']}, {sy['evaluations']} evaluations; issue 24)", "",
             "| workers | evaluations in the loop | loop time | evaluations / s |", "|---|---|---|---|"]
    for w, r in sy["runs"].items():
        lines.append(f"| {w} | {r['loop_evaluations']} | {fmt_time(r['loop_seconds'])} | {r['per_second']:.3g} |")
    ok = "met" if sy["speed_up"] >= GOAL_24_SPEED_UP else "NOT met"
    lines += ["", f"2 workers: {sy['speed_up']:.2f}x the throughput of 1 (goal >= {GOAL_24_SPEED_UP}x: {ok}).", ""]
    return lines


# --------------------------------------------------------------------------------------------------
# comparison with a previous run
# --------------------------------------------------------------------------------------------------
def flat_timings(results: dict) -> dict:
    """The headline timings of a results dict, ``{label: (wall seconds, CPU seconds)}`` (labels stable across
    runs; CPU None when the run did not record it)."""
    flat = {}
    pp = results.get("per_pose")
    if pp:
        for did, d in pp["designs"].items():
            flat[f"per-pose {did}: baseline s/pose ({d['poses']} poses)"] = (d["baseline_per_pose_s"], d.get("baseline_per_pose_cpu_s"))
            flat[f"per-pose {did}: vsmlab s/pose ({d['poses']} poses)"] = (d["ours_per_pose_s"],
                                                                          d.get("ours_per_pose_cpu_s"))
            flat[f"per-pose {did}: vsmlab s/pose (workspace)"] = (d["ours_full_workspace_per_pose_s"],
                                                                 d.get("ours_full_workspace_per_pose_cpu_s"))
    tb = results.get("table")
    if tb:
        for space, s in tb["spaces"].items():
            for g, v in s["geometries"].items():
                flat[f"table N={tb['resolution']} {space} {g}"] = (v["seconds"], v.get("cpu_seconds"))
            flat[f"table N={tb['resolution']} {space} both"] = (s["both_seconds"], s.get("both_cpu_seconds"))
    sc = results.get("scaling")
    if sc:
        for row in sc["rows"]:
            flat[f"scaling {sc['design']} N={row['resolution']}"] = (row["seconds"], row.get("cpu_seconds"))
    ct = results.get("control")
    if ct:
        for label, c in ct["per_pose"].items():
            flat[f"control {label}: ln det s/pose"] = (c["lndet_per_pose_s"], c.get("lndet_per_pose_cpu_s"))
            for q, v in c["quantities"].items():
                flat[f"control {label}: {q} s/pose"] = (v["per_pose_s"], v.get("per_pose_cpu_s"))
        for q, row in ct["maps"]["rows"].items():
            if not row["timed_out"] and not row["status"]:
                flat[f"control map {ct['maps']['design']} {q} (cells {ct['maps']['cells'] or 'default'})"] = (
                    row["seconds"], row.get("cpu_seconds"))
        t1 = ct["table1_commands"]
        flat["control: Table 1 as two commands"] = (t1["both_seconds"], t1.get("both_cpu_seconds"))
    return flat


def wssm_changes(before: dict, after: dict):
    """Largest ``|wssm_after - wssm_before|`` over table cells present in both runs, and the cell count."""
    tb, ta = before.get("table"), after.get("table")
    if not tb or not ta or tb.get("resolution") != ta.get("resolution"):
        return None, 0
    worst, count = 0.0, 0
    for space, s in ta["spaces"].items():
        for g, v in s["geometries"].items():
            old = tb["spaces"].get(space, {}).get("geometries", {}).get(g)
            if not old:
                continue
            prev = {(r["design"], tuple(r["solution"])): r["wssm"] for r in old["rows"]}
            for r in v["rows"]:
                w0 = prev.get((r["design"], tuple(r["solution"])))
                if w0 is None or r["wssm"] is None:
                    continue
                worst = max(worst, abs(r["wssm"] - w0))
                count += 1
    return worst, count


# --------------------------------------------------------------------------------------------------
# summary
# --------------------------------------------------------------------------------------------------
def fmt_time(seconds) -> str:
    """Seconds in a readable unit: ``'1.23 s'``, ``'45.6 ms'``, ``'7.89 µs'``."""
    if seconds is None or not math.isfinite(seconds):
        return "-"
    for unit, scale in (("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("ns", 1e-9)):
        if abs(seconds) >= scale or unit == "ns":
            return f"{seconds / scale:.3g} {unit}"
    return f"{seconds:.3g} s"  # pragma: no cover


def _ratio(x) -> str:
    if x is None or not math.isfinite(x):
        return "-"
    return f"{x:,.0f}x" if x >= 100 else f"{x:.3g}x"


def summary(results: dict, previous=()) -> str:
    """The Markdown summary of a results dict, and of its comparison with earlier runs.

    Parameters
    ----------
    results : dict
        What :func:`main` writes to ``results.json``.
    previous : sequence of (str, dict)
        Earlier results to compare with, each with the name of its file.
    """
    m = results["machine"]
    lines = ["# vsmlab benchmark", "",
             f"{m['date']} · commit {str(m['git_commit'])[:10]}{' (src modified)' if m['src_modified'] else ''} · "
             f"{m['cpu_count']} cores ({m['cpus_available']} available) · load average at start "
             f"{', '.join(f'{v:.2f}' for v in m['load_average_start'] or [])} · Python {m['python']} · "
             f"NumPy {m['numpy']} · SciPy {m['scipy']} · vsmlab {m['vsmlab']}"
             f"{' · QUICK run (smaller sizes)' if results['config']['quick'] else ''}", ""]
    if results.get("label"):
        lines += [f"Label: {results['label']}", ""]
    load = m.get("load_average_start") or []
    if load and m.get("cpus_available") and load[0] > 0.75 * m["cpus_available"]:
        lines += [f"**The machine was busy (load average {load[0]:.2f} on {m['cpus_available']} cores at the start): "
                  "wall times are inflated by other jobs; the CPU-time columns are the steadier comparison.**", ""]
    pp = results.get("per_pose")
    if pp:
        lines += [f"## Per pose against the SLSQP baseline ({pp['poses']} seeded random poses of the "
                  f"N = {pp['resolution']} workspace, geometry {pp['geometry']}, solution all 1s, "
                  f"{pp['starts']} starts)", "",
                  "| design | baseline / pose | vsmlab / pose (batch) | ratio | vsmlab / pose (whole workspace) "
                  "| ratio | ratio (CPU time) | worst gap max | worst gap min | baseline below global max |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for did, d in pp["designs"].items():
            lines.append(
                f"| `{did}` | {fmt_time(d['baseline_per_pose_s'])} | {fmt_time(d['ours_per_pose_s'])} "
                f"({d['poses']}) | {_ratio(d['ratio'])} | {fmt_time(d['ours_full_workspace_per_pose_s'])} "
                f"({d['ours_full_workspace_points']}) | {_ratio(d['ratio_full_workspace'])} | "
                f"{_ratio(d.get('ratio_cpu'))} | "
                f"{d['gap_max']['worst']:+.2e} | {d['gap_min']['worst']:+.2e} | "
                f"{d['gap_max']['poses_baseline_worse']} of {d['poses']} (by up to {d['gap_max']['largest']:.3g}) |")
        lines += ["", "Ratios: baseline time per pose over vsmlab's (the batch of the same poses; the whole workspace); "
                  "the CPU-time ratio is for the batch.", "",
                  "Gaps are ours minus theirs for the maximum and theirs minus ours for the minimum: >= 0 "
                  f"means vsmlab is at least as good; below -{GAP_TOL:g} is flagged."]
        for did, d in pp["designs"].items():
            if d["flag"]:
                lines.append(f"**FLAG: `{did}`: vsmlab is below the baseline optimum (worst gap "
                             f"{d['worst_gap']:+.3e}; max: {d['gap_max']['poses_ours_worse']} poses, "
                             f"min: {d['gap_min']['poses_ours_worse']} poses).**")
            if d["baseline_unsolved_poses"]:
                lines.append(f"Note: the baseline found no feasible end point at {d['baseline_unsolved_poses']} "
                             f"poses of `{did}`.")
        lines.append("")
    tb = results.get("table")
    if tb:
        lines += [f"## Table 1 (N = {tb['resolution']}, all 6 designs and every kinematic solution)", "",
                  "| preload space | geometry A | geometry B | both | both (CPU time) | poses (both) | per pose | "
                  "max abs diff vs reference |", "|---|---|---|---|---|---|---|---|"]
        for space, s in tb["spaces"].items():
            ga, gb = s["geometries"]["A"], s["geometries"]["B"]
            poses = ga["poses"] + gb["poses"]
            diffs = [g.get("max_abs_diff_vs_reference") for g in (ga, gb)]
            diff = "-" if any(v is None for v in diffs) else f"{max(diffs):.1e}"
            lines.append(f"| {space} | {fmt_time(ga['seconds'])} (x{len(ga['seconds_all'])}) | "
                         f"{fmt_time(gb['seconds'])} (x{len(gb['seconds_all'])}) | {fmt_time(s['both_seconds'])} | "
                         f"{fmt_time(s.get('both_cpu_seconds'))} | "
                         f"{poses:,} | {fmt_time(s['both_seconds'] / poses if poses else None)} | {diff} |")
        lines += ["", "(xR: median of R repeats.)"]
        if tb["resolution"] != 201:
            lines.append("The reference check needs N = 201.")
        lines.append("")
    sc = results.get("scaling")
    if sc:
        lines += [f"## Scaling: workspace + stiffness_range of `{sc['design']}` (geometry A, solution all 1s)", "",
                  "| N | poses | total | workspace | stiffness_range | per pose |", "|---|---|---|---|---|---|"]
        for row in sc["rows"]:
            lines.append(f"| {row['resolution']} | {row['poses']:,} | {fmt_time(row['seconds'])} "
                         f"(x{len(row['seconds_all'])}) | {fmt_time(row['workspace_seconds'])} | "
                         f"{fmt_time(row['stiffness_range_seconds'])} | {fmt_time(row['per_pose_s'])} |")
        if sc["exponent_fit"] is not None:
            lines += ["", f"time ~ poses^k: k = {sc['exponent_fit']:.2f} fitted over all rows, "
                          f"{sc['exponent_last_two']:.2f} between the two largest (k = 1: linear growth)."]
        lines.append("")
    ld = results.get("loaded")
    if ld:
        lines += [f"## Under a load: the certified optimiser against the old general path (one SLSQP per pose, "
                  f"{ld['poses']} seeded poses of the N = 201 workspace, geometry A)", "",
                  "| case | old path / pose | vsmlab / pose | ratio | vsmlab / pose (workspace) | ratio | certified | "
                  "worst gap | old path beats the certificate |", "|---|---|---|---|---|---|---|---|---|"]
        for label, c in ld["cases"].items():
            lines.append(f"| {label} | {fmt_time(c['baseline_per_pose_s'])} | {fmt_time(c['ours_per_pose_s'])} | "
                         f"{_ratio(c['ratio'])} | {fmt_time(c['ours_workspace_per_pose_s'])} "
                         f"({c['ours_workspace_points']:,}) | {_ratio(c['ratio_workspace'])} | "
                         f"{100 * c['certified']:.1f}% | {c['worst_gap']:.2g} | {c['old_path_beats_certificate']} |")
        f5 = ld["five_legs"]
        tl = ld["table"]
        lines += ["", f"5R^RR (3-D preload space), whole workspace at N = 101: {f5['poses']:,} poses in "
                      f"{fmt_time(f5['seconds'])}, {100 * f5['certified']:.1f}% certified, worst gap {f5['worst_gap']:.2g}.",
                  f"Table 1 under the load (0, -5), both geometries, N = {tl['resolution']}: "
                  f"{fmt_time(tl['both_seconds'])} (" + ", ".join(
                      f"{g}: {fmt_time(v['seconds'])}, {v['poses']:,} poses, {v['infeasible']} infeasible, worst gap "
                      f"{v['worst_gap']:.2g}" for g, v in tl["geometries"].items()) + ").", ""]
        cases = list(ld["cases"].values())
        geo = [c for c in cases if c["geometric"]]
        plain = [c for c in cases if not c["geometric"] and c["design"] == "4R^RR"]
        loaded = [c for c in cases if not c["geometric"]]  # the geometric term has a goal of its own
        worst = min(c["ratio_workspace"] for c in loaded)
        worst_batch = min(c["ratio"] for c in loaded)
        goal = GOALS_11["per_pose_ratio"]
        lines += ["Goals of issue 11 (information, not assertions):",
                  f"- per pose under a load, whole workspace: smallest ratio {_ratio(worst)} (goal >= {goal:,.0f}x: "
                  f"{'met' if worst >= goal else 'not met'}); in a batch of {ld['poses']} poses "
                  f"{_ratio(worst_batch)} ({'met' if worst_batch >= goal else 'not met'}: each search pays for "
                  f"its 20-50 levels whatever the batch)"]
        if geo and plain:
            q = geo[0]["ours_per_pose_s"] / plain[0]["ours_per_pose_s"]
            lines.append(f"- with the geometric term: {q:.2f}x the loaded time (goal <= 3x: {'met' if q <= 3 else 'not met'})")
        lines.append(f"- 5-leg workspace at N = 101: {fmt_time(f5['seconds'])} (goal <= 10 s: "
                     f"{'met' if f5['seconds'] <= 10 else 'not met'})")
        if tl["resolution"] == 201:
            lines.append(f"- Table 1 under a load, N = 201: {fmt_time(tl['both_seconds'])} (goal <= 5 s: "
                         f"{'met' if tl['both_seconds'] <= 5 else 'not met'})")
        else:
            lines.append(f"- Table 1 under a load was measured at N = {tl['resolution']} only (the goal is N = 201 "
                         "in <= 5 s; at about 25x the poses of N = 41 it is not met)")
        lines.append("")
    # goals of the issue, for information
    goal_lines = []
    if tb and tb["resolution"] == 201 and "consistent" in tb["spaces"]:
        t = tb["spaces"]["consistent"]["both_seconds"]
        goal_lines.append(f"- Table 1, consistent, both geometries, N = 201: {fmt_time(t)} "
                          f"(goal <= {GOALS['table_consistent_both_s']:g} s: "
                          f"{'met' if t <= GOALS['table_consistent_both_s'] else 'not met'})")
    if pp:
        worst = min(d["ratio"] for d in pp["designs"].values())
        flagged = any(d["flag"] for d in pp["designs"].values())
        goal_lines.append(f"- Per pose: smallest ratio {_ratio(worst)} (goal >= {GOALS['per_pose_ratio']:,.0f}x: "
                          f"{'met' if worst >= GOALS['per_pose_ratio'] else 'not met'}); never below the baseline "
                          f"optimum: {'NO (flagged above)' if flagged else 'yes'}")
    if sc and sc["exponent_last_two"] is not None:
        goal_lines.append(f"- Linear growth: k = {sc['exponent_last_two']:.2f} between the two largest grids")
    if goal_lines:
        lines += ["## Goals of issue 5 (information, not assertions)", ""] + goal_lines + [""]
    lines += _synthesis_lines(results)
    lines += _control_lines(results)
    for previous_name, previous in previous:
        before, after = flat_timings(previous), flat_timings(results)
        common = [k for k in after if k in before and before[k][0] and after[k][0]]
        if not common:
            lines += [f"(Nothing in common to compare with {previous_name}.)", ""]
            continue
        pm = previous.get("machine", {})
        label = f"; {previous['label']}" if previous.get("label") else ""
        lines += [f"## Against {previous_name} ({pm.get('date')}, commit "
                  f"{str(pm.get('git_commit'))[:10]}{' (src modified)' if pm.get('src_modified') else ''}{label})", "",
                  "| measurement | before | after | speed-up | speed-up (CPU time) |", "|---|---|---|---|---|"]
        for k in common:
            (b, bc), (a, ac) = before[k], after[k]
            cpu = f"{bc / ac:.3g}x" if bc and ac else "-"
            lines.append(f"| {k} | {fmt_time(b)} | {fmt_time(a)} | {b / a:.3g}x | {cpu} |")
        worst, count = wssm_changes(previous, results)
        if count:
            lines += ["", f"Largest change of a Table 1 wssm against {previous_name}: {worst:.2e} "
                          f"({count} cells compared)."]
        lines.append("")
    return "\n".join(lines)


# --------------------------------------------------------------------------------------------------
# command line
# --------------------------------------------------------------------------------------------------
def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="bench/run.py", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--only", action="append", choices=SECTIONS, metavar="SECTION",
                   help=f"run only this section (repeatable): {', '.join(SECTIONS)}")
    p.add_argument("--quick", action="store_true",
                   help="small sizes for a smoke test (20 poses, N = 41 table, N = 41..161 scaling, 1 repeat)")
    p.add_argument("--output", metavar="FILE",
                   help=f"results file (default {DEFAULT_OUTPUT.relative_to(ROOT)} for a full run; quick and "
                        "--only runs write nothing unless given)")
    p.add_argument("--compare", metavar="FILE", action="append",
                   help=f"earlier results to compare with (repeatable; default: "
                        f"{BEFORE_RESULTS.relative_to(ROOT)} and the output file, those that exist)")
    p.add_argument("--no-compare", action="store_true", help="do not compare with a previous run")
    p.add_argument("--repeats", type=int, default=None, help="repeats per measurement (default 3; quick 1)")
    p.add_argument("--baseline-repeats", type=int, default=None,
                   help="timed runs of the baseline per design (default 2; quick 1)")
    p.add_argument("--poses", type=int, default=None, help="poses of the per-pose comparison (default 200)")
    p.add_argument("--seed", type=int, default=0, help="seed of the pose sample and the baseline starts")
    p.add_argument("--label", default=None,
                   help="free text recorded with the results and shown in the summary (e.g. what code was measured)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--control-timeout", type=float, default=None, metavar="S",
                   help="control section: seconds after which a map or table subprocess is stopped and reported as "
                        "'> S s' (default 300; quick 60)")
    return p


def _positive(name, value):
    if value is not None and value < 1:
        raise SystemExit(f"bench/run.py: error: {name} must be a positive integer, got {value}")
    return value


def run_config(args) -> dict:
    """Sizes of every measurement, from the command line."""
    quick = bool(args.quick)
    return {
        "quick": quick,
        "sections": list(dict.fromkeys(args.only)) if args.only else list(SECTIONS),
        "loaded_poses": 10 if args.quick else 40,
        # N = 201, the goal: some 2.5 s per geometry in this process since the box bounds are compiled
        "loaded_table_resolution": 21 if args.quick else 201,
        "repeats": _positive("--repeats", args.repeats) or (1 if quick else 3),
        "baseline_repeats": _positive("--baseline-repeats", args.baseline_repeats) or (1 if quick else 2),
        "poses": _positive("--poses", args.poses) or (20 if quick else 200),
        "seed": int(args.seed),
        "starts": 3,
        "pp_resolution": 201,
        "table_resolution": 41 if quick else 201,
        "table_budget": 5.0 if quick else 20.0,
        "scaling_resolutions": [41, 81, 161] if quick else [101, 201, 401, 801],
        "scaling_budget": 5.0 if quick else 30.0,
        "synthesis_evaluations": 8 if quick else 40,
        "control_poses": 8 if quick else 200,
        "control_map_cells": 30 if quick else None,  # None: the map's default grid
        "control_table_resolution": 41 if quick else 201,
        "control_timeout": float(args.control_timeout or (60.0 if quick else 300.0)),
    }


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    cfg = run_config(args)
    full = not cfg["quick"] and cfg["sections"] == list(SECTIONS)
    output = Path(args.output) if args.output else (DEFAULT_OUTPUT if full else None)
    if args.no_compare:
        compare = []
    elif args.compare:
        compare = [Path(c) for c in args.compare]
    else:
        compare = [c for c in (BEFORE_RESULTS, output) if c is not None and c.exists()]
    previous = []
    for c in dict.fromkeys(c.resolve() for c in compare):
        try:
            data = json.loads(c.read_text())
        except (OSError, ValueError) as exc:
            if args.compare:
                raise SystemExit(f"bench/run.py: error: cannot read --compare {c}: {exc}") from None
            continue
        if not isinstance(data, dict) or "machine" not in data:
            if args.compare:
                raise SystemExit(f"bench/run.py: error: --compare {c}: not a bench results file")
            continue
        try:
            name = str(c.relative_to(ROOT))
        except ValueError:
            name = str(c)
        previous.append((name, data))

    t_start = time.perf_counter()

    def log(msg):
        if not args.quiet:
            print(f"[{time.perf_counter() - t_start:7.1f} s] {msg}", file=sys.stderr, flush=True)

    results = {"machine": machine_info(), "label": args.label, "config": cfg}
    if "per-pose" in cfg["sections"]:
        results["per_pose"] = per_pose_section(cfg, log)
    if "table" in cfg["sections"]:
        results["table"] = table_section(cfg, log)
    if "scaling" in cfg["sections"]:
        results["scaling"] = scaling_section(cfg, log)
    if "loaded" in cfg["sections"]:
        results["loaded"] = loaded_section(cfg, log)
    if "synthesis" in cfg["sections"]:
        results["synthesis"] = synthesis_section(cfg, log)
    if "control" in cfg["sections"]:
        results["control"] = control_section(cfg, log)
    results["machine"]["load_average_end"] = list(os.getloadavg()) if hasattr(os, "getloadavg") else None
    results["total_seconds"] = time.perf_counter() - t_start
    log("done")

    text = summary(results, previous)
    text += f"\nTotal bench time {fmt_time(results['total_seconds'])}.\n"
    if output is not None:
        with atomic_write(output) as fh:
            json.dump(_clean(results), fh, indent=1, allow_nan=False)
            fh.write("\n")
        text += f"Results written to {output}.\n"
    print(text)
    flagged = any(d["flag"] for d in results.get("per_pose", {}).get("designs", {}).values())
    return 1 if flagged else 0


if __name__ == "__main__":
    sys.exit(main())
