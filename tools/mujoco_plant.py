"""MuJoCo as an external plant for an Invar scene, over the external-plant protocol.

Written from docs/external-plant.md alone (the layout, the session, the refusals), as a plant
that is not Invar's: it compiles the scene's URDF with MuJoCo, holds the joints off the
scene's chain fixed at their locked positions (`[chain] lock`, a mimic's from its leader,
else 0 clamped into the limits, as Invar locks them), binds ADDRESS and serves one host:
Hello checked (joint count, tick, torque commands), Welcome (its states carry velocities; the
host takes poses from the URDF), then one state per command, until the host's Bye.

A command's force on the tool (the host's operators, in a haptic scene) is applied at the
tool point (`[chain] tool_offset` in the tool link's frame) over the step.

MuJoCo's physics are its own: its integrator (Euler, joint damping implicit, by default), its
joint limits (soft constraints), its contacts (off unless --contacts; the scene's obstacles are
not added). The scene's `[plant] damping`, `friction` and `armature` are applied when given.

Usage (never needed by the tests or CI; the venv is tools/speed-vs-mujoco.sh's):

    tools/speed-vs-mujoco.sh --install     # once: tools/.venv-mujoco with mujoco and numpy
    tools/.venv-mujoco/bin/python tools/mujoco_plant.py scenes/trajectory_supervision.toml \\
        --listen unix:/tmp/invar-mujoco.sock &
    target/release/invar run scenes/trajectory_supervision.toml \\
        --set plant.kind=external --set plant.address=unix:/tmp/invar-mujoco.sock
"""

import argparse
import math
import os
import re
import socket
import struct
import sys
import tempfile
import tomllib
import xml.etree.ElementTree as ET

# The protocol (docs/external-plant.md, "Layout").
MAGIC = b"INVL"
VERSION = 1
HELLO, WELCOME, STATE, COMMAND, BYE = 1, 2, 3, 4, 5
HEADER = struct.Struct("<4sHHIHHQd")  # magic, version, kind, length, joints, flags, seq, time
MAX_JOINTS = 16
VELOCITY = 1 << 0
TORQUE = 0
MODE_BITS = 0x00FF
TOOL_FORCE = 0x0100  # a Hello's and a Command's flags: the commands carry a force on the tool


class ProtocolError(Exception):
    """A datagram that is not one valid message."""


def encode(kind, joints, flags, seq, time, values):
    payload = struct.pack(f"<{len(values)}d", *values)
    return HEADER.pack(MAGIC, VERSION, kind, HEADER.size + len(payload), joints, flags, seq, time) + payload


def decode(data):
    """(kind, joints, flags, seq, time, values) of one datagram, checked as the page says."""
    if len(data) < HEADER.size:
        raise ProtocolError(f"{len(data)} bytes: a message needs {HEADER.size}")
    magic, version, kind, length, joints, flags, seq, time = HEADER.unpack_from(data)
    if magic != MAGIC:
        raise ProtocolError(f"magic {magic!r}, not INVL")
    if version != VERSION:
        raise ProtocolError(f"version {version}, this plant speaks {VERSION}")
    if joints > MAX_JOINTS:
        raise ProtocolError(f"{joints} joints, at most {MAX_JOINTS}")
    if kind in (HELLO, COMMAND) and flags & ~(MODE_BITS | TOOL_FORCE):
        raise ProtocolError(f"command flags {flags:#06x} with undefined bits")
    expected = {HELLO: 1, COMMAND: joints + (3 if flags & TOOL_FORCE else 0), BYE: 0}
    if kind not in expected:
        raise ProtocolError(f"a message of kind {kind} from the host")
    if length != len(data) or length != HEADER.size + 8 * expected[kind]:
        raise ProtocolError(f"length {length} in the header, {len(data)} received, {HEADER.size + 8 * expected[kind]} expected")
    values = struct.unpack_from(f"<{expected[kind]}d", data, HEADER.size)
    if not all(math.isfinite(v) for v in values + (time,)):
        raise ProtocolError("a value that is not finite")
    return kind, joints, flags, seq, time, values


def chain_urdf(scene, scene_dir, tmp):
    """The scene's URDF with every movable joint off its chain made fixed at its locked
    position, and a <mujoco> compiler element for meshes named by package:// paths; the
    chain's joint names, root to tool."""
    urdf = os.path.normpath(os.path.join(scene_dir, scene["robot"]))
    chain = scene.get("chain", {})
    if "base" in chain or "mount_xyz" in chain or "mount_rpy" in chain:
        sys.exit("mujoco_plant.py: [chain] base and mountings are not supported")
    tree = ET.parse(urdf)
    robot = tree.getroot()
    joints = {j.get("name"): j for j in robot.findall("joint")}
    parent_of = {j.find("child").get("link"): j for j in joints.values()}
    links = [l.get("name") for l in robot.findall("link")]
    tool = chain.get("tool")
    if tool is None:
        # The deepest leaf, as Invar picks it.
        def depth(link):
            d = 0
            while link in parent_of:
                link, d = parent_of[link].find("parent").get("link"), d + 1
            return d

        parents = {j.find("parent").get("link") for j in joints.values()}
        leaves = [l for l in links if l not in parents]
        tool = max(leaves, key=depth)
    path_up, link = [], tool
    while link in parent_of:
        j = parent_of[link]
        path_up.append(j.get("name"))
        link = j.find("parent").get("link")
    on_path = set(path_up)
    tool_link = tool
    movable = [n for n, j in joints.items() if j.get("type") in ("revolute", "continuous", "prismatic")]
    # Root to tool, as Invar numbers the chain's joints (not the file's order).
    names = [n for n in reversed(path_up) if n in movable]
    locks = dict(chain.get("lock", {}))

    def lock_at(name):
        if name in locks:
            return locks[name]
        j = joints[name]
        mimic = j.find("mimic")
        if mimic is not None and mimic.get("joint") in locks:
            return float(mimic.get("multiplier", 1.0)) * lock_at(mimic.get("joint")) + float(mimic.get("offset", 0.0))
        limit = j.find("limit")
        lo = float(limit.get("lower", 0.0)) if limit is not None else 0.0
        hi = float(limit.get("upper", 0.0)) if limit is not None else 0.0
        return min(max(0.0, lo), hi) if j.get("type") != "continuous" else 0.0

    for name in movable:
        if name in on_path:
            continue
        j = joints[name]
        q = lock_at(name)
        if q != 0.0 and j.get("type") != "prismatic":
            sys.exit(f"mujoco_plant.py: joint {name} locked at {q}: only prismatic joints lock off 0 here")
        if q != 0.0:
            origin = j.find("origin")
            if origin is None:
                origin = ET.SubElement(j, "origin")
            xyz = [float(v) for v in origin.get("xyz", "0 0 0").split()]
            rpy = [float(v) for v in origin.get("rpy", "0 0 0").split()]
            axis = [float(v) for v in (j.find("axis").get("xyz") if j.find("axis") is not None else "1 0 0").split()]
            d = rotate(rpy, [a * q for a in axis])
            origin.set("xyz", " ".join(repr(x + y) for x, y in zip(xyz, d)))
        j.set("type", "fixed")
        for tag in ("mimic", "limit", "axis", "dynamics"):
            for e in j.findall(tag):
                j.remove(e)
    # Visuals dropped, collision meshes named by absolute paths (package://NAME/… found in an
    # ancestor folder of the URDF named NAME, or holding NAME, as Invar resolves them).
    for link in robot.findall("link"):
        for v in link.findall("visual"):
            link.remove(v)
    for mesh in robot.iter("mesh"):
        mesh.set("filename", resolve(mesh.get("filename"), os.path.dirname(urdf)))
    compiler = ET.Element("mujoco")
    ET.SubElement(compiler, "compiler", strippath="false", balanceinertia="true", fusestatic="false")
    robot.insert(0, compiler)
    path = os.path.join(tmp, "plant.urdf")
    tree.write(path)
    return path, names, tool_link


def resolve(name, base):
    """A URDF resource as an absolute path."""
    if name.startswith("file://"):
        return name[len("file://"):]
    if name.startswith("package://"):
        package, _, rest = name[len("package://"):].lstrip("/").partition("/")
        d = base
        while True:
            if os.path.basename(d) == package:
                return os.path.join(d, rest)
            if os.path.isdir(os.path.join(d, package)):
                return os.path.join(d, package, rest)
            if os.path.dirname(d) == d:
                sys.exit(f"mujoco_plant.py: {name}: no folder {package} above {base}")
            d = os.path.dirname(d)
    return os.path.join(base, name)


def rotate(rpy, v):
    """v rotated by URDF's fixed-axis roll, pitch, yaw."""
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    m = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    return [sum(m[i][k] * v[k] for k in range(3)) for i in range(3)]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scene")
    ap.add_argument("--listen", required=True, help="unix:PATH or udp:HOST:PORT")
    ap.add_argument("--substeps", type=int, default=1, help="MuJoCo steps per tick (default 1)")
    ap.add_argument("--integrator", default="Euler", choices=["Euler", "RK4", "implicit", "implicitfast"])
    ap.add_argument("--contacts", action="store_true", help="keep MuJoCo's contacts (default off)")
    ap.add_argument("--idle", type=float, default=30.0, help="seconds to wait for the host")
    a = ap.parse_args()
    import mujoco

    with open(a.scene, "rb") as f:
        scene = tomllib.load(f)
    dt = float(scene["dt"])
    with tempfile.TemporaryDirectory() as tmp:
        path, names, tool_link = chain_urdf(scene, os.path.dirname(os.path.abspath(a.scene)), tmp)
        model = mujoco.MjModel.from_xml_path(path)
    n = len(names)
    if model.nv != n:
        sys.exit(f"mujoco_plant.py: MuJoCo has {model.nv} degrees of freedom, the chain {n} ({names})")
    qadr = [model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in names]
    vadr = [model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)] for j in names]
    model.opt.timestep = dt / a.substeps
    model.opt.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{a.integrator.upper()}")
    if not a.contacts:
        model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    plant = scene.get("plant", {})
    for key, field in (("damping", "dof_damping"), ("friction", "dof_frictionloss"), ("armature", "dof_armature")):
        if key in plant:
            for k, v in enumerate(plant[key]):
                getattr(model, field)[vadr[k]] = v
    tool_body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, tool_link)
    tool_offset = [float(v) for v in scene.get("chain", {}).get("tool_offset", [0.0, 0.0, 0.0])]
    data = mujoco.MjData(model)
    for k, v in enumerate(scene["initial_q"]):
        data.qpos[qadr[k]] = v
    for k, v in enumerate(scene.get("initial_qd", [0.0] * n)):
        data.qvel[vadr[k]] = v
    mujoco.mj_forward(model, data)

    scheme, _, where = a.listen.partition(":")
    if scheme == "unix":
        sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
        if os.path.exists(where):
            os.unlink(where)
        sock.bind(where)
    elif scheme == "udp":
        host, _, port = where.rpartition(":")
        sock = socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET, socket.SOCK_DGRAM)
        sock.bind((host.strip("[]"), int(port)))
    else:
        sys.exit(f"--listen {a.listen}: `unix:PATH` or `udp:HOST:PORT` expected")
    sock.settimeout(a.idle)
    print(f"MuJoCo {mujoco.__version__} serving {n} joints of {a.scene} on {a.listen}", file=sys.stderr)

    def receive():
        try:
            data_, peer_ = sock.recvfrom(2048)
        except socket.timeout:
            sys.exit(f"mujoco_plant.py: the host was silent for {a.idle} s")
        return decode(data_), peer_

    (kind, joints, flags, _, _, values), peer = receive()
    if kind != HELLO:
        sys.exit(f"mujoco_plant.py: a Hello expected first, got kind {kind}")
    mode = flags & MODE_BITS
    if flags & TOOL_FORCE and tool_body < 0:
        sys.exit(f"mujoco_plant.py: the host pushes on the tool, and MuJoCo has no body {tool_link}")
    if joints != n or abs(values[0] - dt) > 1e-12 * dt or mode != TORQUE:
        sock.sendto(encode(BYE, 0, 0, 0, 0.0, []), peer)
        sys.exit(f"mujoco_plant.py: the host has {joints} joints, tick {values[0]} s, mode {mode}; the scene {n}, {dt} s, torques")
    sock.sendto(encode(WELCOME, n, VELOCITY, 0, 0.0, [dt]), peer)
    seq, t = 0, 0.0

    def state():
        q = [float(data.qpos[i]) for i in qadr]
        qd = [float(data.qvel[i]) for i in vadr]
        sock.sendto(encode(STATE, n, VELOCITY, seq, t, q + qd), peer)

    state()
    while True:
        (kind, joints, flags, cseq, _, values), peer = receive()
        mode = flags & MODE_BITS
        if kind == BYE:
            print(f"served {seq} ticks to t = {t:.6f} s", file=sys.stderr)
            return
        if kind != COMMAND or joints != n or mode != TORQUE:
            sys.exit(f"mujoco_plant.py: kind {kind}, {joints} joints, mode {mode}: torques for {n} expected")
        if cseq < seq:
            continue  # a command for an older state: dropped
        if cseq > seq:
            sys.exit(f"mujoco_plant.py: a command for state {cseq}, ahead of the last sent ({seq})")
        data.qfrc_applied[:] = 0.0
        for k, v in enumerate(values[:n]):
            data.qfrc_applied[vadr[k]] = v
        if flags & TOOL_FORCE:
            # The force at the tool point (the tool link's frame at its offset), as a generalised
            # force through the tool body's Jacobian at this state.
            mujoco.mj_kinematics(model, data)
            mujoco.mj_comPos(model, data)
            point = data.xpos[tool_body] + data.xmat[tool_body].reshape(3, 3) @ tool_offset
            mujoco.mj_applyFT(model, data, list(values[n:]), [0.0, 0.0, 0.0], point, tool_body, data.qfrc_applied)
        for _ in range(a.substeps):
            mujoco.mj_step(model, data)
        seq += 1
        t = seq * dt
        state()


if __name__ == "__main__":
    main()
