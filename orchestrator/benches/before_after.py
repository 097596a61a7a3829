#!/usr/bin/env python3
"""Before/after wall time of `rubsim run` for two builds on the same machine (BENCHMARKS.md).

    python3 orchestrator/benches/before_after.py REV [--reps N] [--before-dir DIR]

Builds REV in a git worktree of its own (or takes an existing checkout with built release
binaries, --before-dir) and this checkout, then runs each case with the two builds alternately, best of N, and prints a Markdown table: ns per fine step from
`summary.json`'s `performance.wall_s` (the rig's build excluded, recording included) and the
real-time factor. Each build runs its own scenario files, with overrides both understand.
"""
import argparse
import json
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parents[2]
DT_PLANT = 1e-5  # ΔtS of the reference scenarios [s]
SHORT = ["--set", "unbalance.t_on=0.0", "--set", "timing.t_end=2.0", "--set", "metrics.steady_window=0.5"]
FREE = ["--set", "ring.clearance=0.015"]  # the ring out of reach: free flight
FULL = ["--set", 'reduction.kind="full"']
CASES = [  # (label, scenario, arguments, simulated time [s])
    ("free flight, Craig–Bampton", "passive-500rpm.toml", SHORT + FREE, 2.0),
    ("free flight, full FE", "passive-500rpm.toml", SHORT + FREE + FULL, 2.0),
    ("passive rub, Craig–Bampton", "passive-500rpm.toml", SHORT, 2.0),
    ("passive rub, full FE", "passive-500rpm.toml", SHORT + FULL, 2.0),
    ("active rub, Craig–Bampton, in process", "active-500rpm.toml", SHORT + ["--in-process"], 2.0),
    ("active rub, full FE, in process", "active-500rpm.toml", SHORT + FULL + ["--in-process"], 2.0),
    ("passive reference, 8 s", "passive-500rpm.toml", [], 8.0),
    ("active reference, 8 s, in process", "active-500rpm.toml", ["--in-process"], 8.0),
    ("active reference, 8 s, two processes, hybrid", "active-500rpm.toml", ["--wait", "hybrid"], 8.0),
]


def build(rev: str) -> Path:
    """A worktree of `rev` with its release binaries built."""
    tree = Path(tempfile.gettempdir()) / f"rubsim-before-{rev}"
    if not tree.exists():
        subprocess.run(["git", "-C", str(HERE), "worktree", "add", "--detach", str(tree), rev], check=True)
    packages = ["-p", "rubsim-plant", "-p", "rubsim-controller", "-p", "rubsim-orchestrator"]
    subprocess.run(["cargo", "build", "--release", *packages], cwd=tree, check=True)
    return tree


def wall(tree: Path, scenario: str, args: list, out: Path) -> float:
    """Wall time of one run [s]."""
    command = [str(tree / "target/release/rubsim"), "run", str(tree / "scenarios" / scenario), "--force", "--out"]
    subprocess.run(command + [str(out)] + args, check=True, stdout=subprocess.DEVNULL)
    return json.loads((out / "summary.json").read_text())["performance"]["wall_s"]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rev", help="the revision to compare with (the 'before')")
    parser.add_argument("--reps", type=int, default=3, help="runs per case and build; the best counts")
    parser.add_argument("--before-dir", type=Path, help="a checkout of REV with built release binaries")
    a = parser.parse_args()
    if a.reps < 1:
        print(f"error: --reps {a.reps}: must be at least 1", file=sys.stderr)
        return 2
    subprocess.run(["cargo", "build", "--release"], cwd=HERE, check=True)
    builds = {"before": a.before_dir or build(a.rev), "after": HERE}
    print(f"| case | {a.rev} ns | now ns | speed-up | real-time factor |")
    print("|---|---|---|---|---|")
    with tempfile.TemporaryDirectory(prefix="rubsim-before-after-") as scratch:
        for label, scenario, args, simulated in CASES:
            best = {name: float("inf") for name in builds}
            for _ in range(a.reps):
                for name, tree in builds.items():
                    best[name] = min(best[name], wall(tree, scenario, args, Path(scratch) / name))
            before, after = (best[k] * 1e9 / (simulated / DT_PLANT) for k in ("before", "after"))
            rt = f"{simulated / best['before']:.1f} → {simulated / best['after']:.1f}"
            print(f"| {label} | {before:.0f} | {after:.0f} | {before / after:.2f}× | {rt} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
