#!/usr/bin/env python3
"""Invar's closed-loop tick against MuJoCo's bare physics step on the same URDF, in one run.

Cases (`--case`, default all, each side by side, alternating):

- `vishard3`: robots/vishard3/vishard3.urdf, contacts disabled (the chain is contact-free),
  against `scenes/trajectory_supervision.toml`.
- `panda`: the published Panda URDF (robots/example-robot-data, 9 DoF with the fingers,
  visuals discarded, the collision STLs as published), contacts disabled, against
  `scenes/panda_workspace.toml`.
- `panda-contacts`: the same Panda with MuJoCo's default contacts (between the links, as
  MuJoCo filters them), against `scenes/panda_obstacles.toml` (24 collision rows, colliders
  in rapier).

MuJoCo compiles the URDF itself, dt = 0.5 ms, stepped by its C `rollout` (no Python per step),
zero controls; per run the median of five rollouts of 15 s each (warm, as Invar's p50 is).
Invar: `invar run SCENE --headless` (sensing, model, every plugin, the supervisor, actuation
and rapier's step), the report's tick p50. Per case: the medians, their ratio and the median
of the per-run ratios.

    tools/speed-vs-mujoco.sh [--install] [--runs 5] [--case panda]
"""
import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PANDA = os.path.join(ROOT, "robots/example-robot-data/robots/panda_description")

# case: (URDF loader, contacts, Invar scene, goal on the ratio)
CASES = {
    "vishard3": ("vishard3", False, "trajectory_supervision", 1.5),
    "panda": ("panda", False, "panda_workspace", 2.0),
    "panda-contacts": ("panda", True, "panda_obstacles", 2.5),
}


def urdf_path(robot: str, tmp: str) -> str:
    """The URDF MuJoCo compiles: the ViSHaRD3's as shipped; the Panda's with a `<mujoco>`
    compiler element naming its collision meshes' folder (MuJoCo strips `package://` paths to
    file names) and discarding visuals."""
    if robot == "vishard3":
        return os.path.join(ROOT, "robots/vishard3/vishard3.urdf")
    with open(os.path.join(PANDA, "urdf/panda.urdf")) as f:
        text = f.read()
    compiler = (
        f'<mujoco><compiler meshdir="{os.path.join(PANDA, "meshes/collision")}" '
        'strippath="true" discardvisual="true" balanceinertia="true"/></mujoco>'
    )
    text = re.sub(r"(<robot[^>]*>)", r"\1" + compiler, text, count=1)
    path = os.path.join(tmp, "panda.urdf")
    with open(path, "w") as f:
        f.write(text)
    return path


def mujoco_step_us(urdf: str, contacts: bool, steps: int) -> float:
    import mujoco
    import numpy as np
    from mujoco import rollout

    model = mujoco.MjModel.from_xml_path(urdf)
    model.opt.timestep = 0.0005
    if not contacts:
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


def invar_tick_us(binary: str, scene: str) -> float:
    with tempfile.NamedTemporaryFile(suffix=".json", delete=False) as f:
        report = f.name
    subprocess.run(
        [binary, "run", os.path.join(ROOT, f"scenes/{scene}.toml"), "--headless", "--quiet", "--report", report],
        check=True,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    with open(report) as f:
        p50 = json.load(f)["tick_us"]["p50"]
    os.unlink(report)
    return p50


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--steps", type=int, default=30000, help="MuJoCo steps per run (15 s at 2 kHz)")
    ap.add_argument("--case", choices=sorted(CASES), action="append", help="default: every case")
    ap.add_argument("--invar", default=os.path.join(ROOT, "target/release/invar"))
    a = ap.parse_args()
    if not os.path.exists(a.invar):
        sys.exit(f"{a.invar} not found: cargo build --release first")
    import mujoco

    with tempfile.TemporaryDirectory() as tmp:
        for case in a.case or list(CASES):
            robot, contacts, scene, goal = CASES[case]
            urdf = urdf_path(robot, tmp)
            mj, inv = [], []
            for _ in range(a.runs):
                mj.append(mujoco_step_us(urdf, contacts, a.steps))
                inv.append(invar_tick_us(a.invar, scene))
            m, i = statistics.median(mj), statistics.median(inv)
            what = "default contacts" if contacts else "contacts off"
            print(f"[{case}] MuJoCo {mujoco.__version__} bare step ({what}): {m:.2f} µs median of {a.runs} ({', '.join(f'{x:.2f}' for x in mj)})")
            print(f"[{case}] Invar whole tick p50, {scene}: {i:.2f} µs median of {a.runs} ({', '.join(f'{x:.2f}' for x in inv)})")
            print(f"[{case}] ratio of the medians {i / m:.2f} (goal ≤ {goal})")
            # Each run's MuJoCo and Invar figures are taken back to back, so their ratio sees one
            # state of a shared machine; the median of those ratios is the steadier figure.
            pairs = sorted(b / a for a, b in zip(mj, inv))
            print(f"[{case}] median of the {a.runs} per-run ratios {statistics.median(pairs):.2f} ({', '.join(f'{x:.2f}' for x in pairs)})")


if __name__ == "__main__":
    main()
