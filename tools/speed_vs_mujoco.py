#!/usr/bin/env python3
"""Invar's closed-loop tick against MuJoCo's bare physics step on the same URDF, in one run.

MuJoCo: robots/vishard3/vishard3.urdf compiled by MuJoCo itself, dt = 0.5 ms, contacts disabled
(the chain is contact-free), stepped by its C `rollout` (no Python per step), zero controls;
per run the median of five rollouts of 15 s each (warm, as Invar's p50 is).
Invar: `invar run scenes/trajectory_supervision.toml --headless` (sensing, model, every plugin,
the supervisor, actuation and rapier's step), the report's tick p50. Alternating runs; the
medians, their ratio and the median of the per-run ratios are printed.

    tools/speed-vs-mujoco.sh [--install] [--runs 5]
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def mujoco_step_us(steps: int) -> float:
    import mujoco
    import numpy as np
    from mujoco import rollout

    model = mujoco.MjModel.from_xml_path(os.path.join(ROOT, "robots/vishard3/vishard3.urdf"))
    model.opt.timestep = 0.0005
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    data = mujoco.MjData(model)
    nstate = mujoco.mj_stateSize(model, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    init = np.zeros((1, nstate))
    mujoco.mj_getState(model, data, init[0], mujoco.mjtState.mjSTATE_FULLPHYSICS)
    control = np.zeros((1, steps, model.nu))
    # Several rollouts, the median per-step time: warm, like the p50 of Invar's ticks.
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        rollout.rollout(model, data, init, control, nstep=steps)
        times.append((time.perf_counter() - t0) / steps * 1e6)
    return statistics.median(times)


def invar_tick_us(binary: str) -> float:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        report = f.name
    subprocess.run(
        [binary, "run", os.path.join(ROOT, "scenes/trajectory_supervision.toml"), "--headless", "--quiet", "--report", report],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    with open(report) as f:
        p50 = json.load(f)["tick_us"]["p50"]
    os.unlink(report)
    return p50


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--steps", type=int, default=30000, help="MuJoCo steps per run (15 s at 2 kHz)")
    ap.add_argument("--invar", default=os.path.join(ROOT, "target/release/invar"))
    a = ap.parse_args()
    if not os.path.exists(a.invar):
        sys.exit(f"{a.invar} not found: cargo build --release first")
    mj, inv = [], []
    for _ in range(a.runs):
        mj.append(mujoco_step_us(a.steps))
        inv.append(invar_tick_us(a.invar))
    import mujoco

    m, i = statistics.median(mj), statistics.median(inv)
    print(f"MuJoCo {mujoco.__version__} bare step (contacts off): {m:.2f} µs median of {a.runs} ({', '.join(f'{x:.2f}' for x in mj)})")
    print(f"Invar whole tick p50, trajectory_supervision: {i:.2f} µs median of {a.runs} ({', '.join(f'{x:.2f}' for x in inv)})")
    print(f"ratio of the medians {i / m:.2f} (goal ≤ 1.5)")
    # Each run's MuJoCo and Invar figures are taken back to back, so their ratio sees one state
    # of a shared machine; the median of those ratios is the steadier figure.
    pairs = sorted(b / a for a, b in zip(mj, inv))
    print(f"median of the {a.runs} per-run ratios {statistics.median(pairs):.2f} ({', '.join(f'{x:.2f}' for x in pairs)})")


if __name__ == "__main__":
    main()
