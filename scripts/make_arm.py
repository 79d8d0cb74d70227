"""Generate ``models/ur5_arm.xml`` (Menagerie style) from the installed UR5 URDF (issue 3).

The URDF is the one shipped by the ``example-robot-data`` wheel
(``cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf``);
its Python loader is not used, the files are located from the installed distribution.

What the generated MJCF carries, and where it comes from:

- bodies = URDF links along the serial chain; body pos/quat = joint origin, so every
  body frame *is* the URDF link frame (the STL meshes need no offset);
- inertials copied exactly (mass, COM, full inertia tensor, rotated into the link
  frame when the URDF gives an inertial rpy), written with ``repr`` precision;
- joints: axis and range from the URDF; damping, armature and frictionloss zero
  (so MuJoCo and Pinocchio dynamics agree);
- ``motor`` actuators named after the joints, ctrlrange = URDF effort
  (150, 150, 150, 28, 28, 28 N·m, the UR5 torque limits);
- default classes: ``ur5`` (joints), ``ur5_large``/``ur5_small`` (torque classes),
  ``ur5_visual`` (STL meshes, group 2, no contact: composition strips this class) and
  ``ur5_collision`` (primitive capsules/cylinders approximating the links, group 3);
- an end body ``tool0`` (the UR tool flange, URDF ``wrist_3_link-tool0_fixed_joint``);
- a ``home`` keyframe.

The STL meshes are copied to ``models/assets/ur5/``. Run ``python scripts/make_arm.py``;
``--check`` exits 1 when the committed file differs from what would be generated.
"""

from __future__ import annotations

import argparse
import importlib.metadata
import math
import shutil
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
OUT_XML = ROOT / "models" / "ur5_arm.xml"
ASSETS = ROOT / "models" / "assets" / "ur5"
URDF_REL = "cmeel.prefix/share/example-robot-data/robots/ur_description/urdf/ur5_robot.urdf"
MESH_REL = "cmeel.prefix/share/example-robot-data/robots/ur_description/meshes/ur5/collision"

CHAIN = (
    "shoulder_pan_joint", "shoulder_lift_joint", "elbow_joint",
    "wrist_1_joint", "wrist_2_joint", "wrist_3_joint",
)
#: The home posture (rad): upper arm up, forearm level, flange pointing down.
HOME_Q = (0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0)

MESH_OF = {
    "base_link": "base", "shoulder_link": "shoulder", "upper_arm_link": "upperarm",
    "forearm_link": "forearm", "wrist_1_link": "wrist1", "wrist_2_link": "wrist2",
    "wrist_3_link": "wrist3",
}

# Primitive collision geoms in each link frame (fitted by eye to the STL bounding boxes):
# (type, size, fromto or pos). Units m.
COLLISION = {
    "base_link": [("cylinder", "0.075 0.043", "pos", "0 0 0.043")],
    "shoulder_link": [("cylinder", "0.06", "fromto", "0 0 -0.066 0 0 0.068")],
    "upper_arm_link": [
        ("cylinder", "0.06", "fromto", "0 -0.065 0 0 0.069 0"),
        ("capsule", "0.054", "fromto", "0 0 0.07 0 0 0.36"),
        ("cylinder", "0.058", "fromto", "0 -0.065 0.425 0 0.069 0.425"),
    ],
    "forearm_link": [
        ("capsule", "0.045", "fromto", "0 0 0.06 0 0 0.36"),
        ("cylinder", "0.04", "fromto", "0 0 0.36 0 0 0.43"),
    ],
    "wrist_1_link": [("cylinder", "0.04", "fromto", "0 0.048 0 0 0.132 0")],
    "wrist_2_link": [("cylinder", "0.04", "fromto", "0 0 0.049 0 0 0.133")],
    "wrist_3_link": [("cylinder", "0.0375", "fromto", "0 0.047 0 0 0.082 0")],
}


def find_urdf() -> Path:
    """The UR5 URDF of the installed example-robot-data distribution (one-line error if absent)."""
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        raise SystemExit("make_arm: example-robot-data is not installed (pip install example-robot-data)")
    path = Path(str(dist.locate_file(URDF_REL)))
    if not path.is_file():
        raise SystemExit(f"make_arm: {path} not found in the installed example-robot-data")
    return path


def fmt(x: float) -> str:
    """Shortest round-trip text of a float; integers without a trailing '.0'."""
    x = float(x)
    if x == 0.0:
        return "0"
    if x == int(x) and abs(x) < 1e15:
        return str(int(x))
    return repr(x)


def vec(v) -> str:
    return " ".join(fmt(x) for x in v)


def rpy_matrix(rpy) -> np.ndarray:
    r, p, y = rpy
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
    ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
    rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
    return rz @ ry @ rx


def rpy_quat(rpy) -> tuple[float, float, float, float]:
    """URDF rpy (R = Rz(y) Ry(p) Rx(r)) → MuJoCo quaternion (w, x, y, z)."""
    r, p, y = (0.5 * a for a in rpy)
    cr, sr, cp, sp, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def floats(text: str | None, n: int = 3) -> tuple[float, ...]:
    return tuple(float(v) for v in (text or " ".join(["0"] * n)).split())


def origin(el: ET.Element | None) -> tuple[tuple[float, ...], tuple[float, ...]]:
    if el is None:
        return (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    return floats(el.get("xyz")), floats(el.get("rpy"))


def pose_attrs(xyz, rpy) -> str:
    out = f' pos="{vec(xyz)}"' if any(xyz) else ""
    if any(rpy):
        out += f' quat="{vec(rpy_quat(rpy))}"'
    return out


def inertial_xml(link: ET.Element) -> str:
    """The link's URDF inertial, exactly: diaginertia when diagonal in the link frame, else fullinertia."""
    inert = link.find("inertial")
    if inert is None:
        raise SystemExit(f"make_arm: link {link.get('name')} has no inertial")
    xyz, rpy = origin(inert.find("origin"))
    mass = float(inert.find("mass").get("value"))
    i = inert.find("inertia")
    g = {k: float(i.get(k, "0")) for k in ("ixx", "iyy", "izz", "ixy", "ixz", "iyz")}
    tensor = np.array([[g["ixx"], g["ixy"], g["ixz"]], [g["ixy"], g["iyy"], g["iyz"]], [g["ixz"], g["iyz"], g["izz"]]])
    if any(rpy):
        rot = rpy_matrix(rpy)
        tensor = rot @ tensor @ rot.T
    off = (tensor[0, 1], tensor[0, 2], tensor[1, 2])
    if any(off):
        tail = f'fullinertia="{vec((tensor[0, 0], tensor[1, 1], tensor[2, 2], *off))}"'
    else:
        tail = f'diaginertia="{vec(np.diag(tensor))}"'
    return f'<inertial pos="{vec(xyz)}" mass="{fmt(mass)}" {tail}/>'


def generate(urdf_path: Path) -> str:
    """The MJCF text for the URDF at ``urdf_path`` (deterministic: same URDF, same bytes)."""
    robot = ET.parse(urdf_path).getroot()
    links = {el.get("name"): el for el in robot.findall("link")}
    joints = {el.get("name"): el for el in robot.findall("joint")}
    for name in CHAIN:
        if name not in joints:
            raise SystemExit(f"make_arm: joint {name} missing from {urdf_path}")
    tool = joints["wrist_3_link-tool0_fixed_joint"]

    lines: list[str] = []
    add = lines.append
    add('<!-- Generated by scripts/make_arm.py from example-robot-data ur5_robot.urdf. Do not edit. -->')
    add('<mujoco model="ur5">')
    add('  <compiler angle="radian" meshdir="assets/ur5" autolimits="true" inertiafromgeom="false"/>')
    add("")
    add("  <default>")
    add('    <default class="ur5">')
    add('      <joint damping="0" armature="0" frictionloss="0"/>')
    add('      <site size="0.005" group="4" rgba="1 0.4 0 1"/>')
    add('      <default class="ur5_large">')
    add('        <motor ctrlrange="-150 150"/>')
    add("      </default>")
    add('      <default class="ur5_small">')
    add('        <motor ctrlrange="-28 28"/>')
    add("      </default>")
    add('      <default class="ur5_visual">')
    add('        <geom type="mesh" contype="0" conaffinity="0" group="2" mass="0" rgba="0.7 0.7 0.72 1"/>')
    add("      </default>")
    add('      <default class="ur5_collision">')
    add('        <geom group="3" mass="0" rgba="0.2 0.5 0.8 0.5"/>')
    add("      </default>")
    add("    </default>")
    add("  </default>")
    add("")
    add("  <asset>")
    for mesh in MESH_OF.values():
        add(f'    <mesh name="{mesh}" file="{mesh}.stl"/>')
    add("  </asset>")
    add("")
    add("  <worldbody>")

    def link_geoms(link: str, ind: str) -> None:
        add(f'{ind}<geom class="ur5_visual" mesh="{MESH_OF[link]}"/>')
        for gtype, size, key, where in COLLISION[link]:
            add(f'{ind}<geom class="ur5_collision" type="{gtype}" size="{size}" {key}="{where}"/>')

    ind = "    "
    add(f'{ind}<body name="base_link" childclass="ur5">')
    add(f"{ind}  {inertial_xml(links['base_link'])}")
    link_geoms("base_link", ind + "  ")
    depth = 1
    for name in CHAIN:
        j = joints[name]
        child = j.find("child").get("link")
        xyz, rpy = origin(j.find("origin"))
        ind = "    " + "  " * depth
        add(f'{ind}<body name="{child}"{pose_attrs(xyz, rpy)}>')
        add(f"{ind}  {inertial_xml(links[child])}")
        lim = j.find("limit")
        rng = f'{fmt(float(lim.get("lower")))} {fmt(float(lim.get("upper")))}'
        add(f'{ind}  <joint name="{name}" axis="{vec(floats(j.find("axis").get("xyz")))}" range="{rng}"/>')
        link_geoms(child, ind + "  ")
        depth += 1
    xyz, rpy = origin(tool.find("origin"))
    ind = "    " + "  " * depth
    add(f'{ind}<body name="tool0"{pose_attrs(xyz, rpy)}>')
    add(f"{ind}  {inertial_xml(links['tool0'])}")
    add(f'{ind}  <site name="flange"/>')
    add(f"{ind}</body>")
    for d in range(depth - 1, -1, -1):
        add("    " + "  " * d + "</body>")
    add("  </worldbody>")
    add("")
    add("  <actuator>")
    for name in CHAIN:
        effort = float(joints[name].find("limit").get("effort"))
        cls = {150.0: "ur5_large", 28.0: "ur5_small"}.get(effort)
        if cls is None:
            raise SystemExit(f"make_arm: joint {name} effort {effort:g} is not a UR5 torque class (150 or 28)")
        add(f'    <motor class="{cls}" name="{name}" joint="{name}"/>')
    add("  </actuator>")
    add("")
    add("  <keyframe>")
    add(f'    <key name="home" qpos="{vec(HOME_Q)}" ctrl="0 0 0 0 0 0"/>')
    add("  </keyframe>")
    add("</mujoco>")
    return "\n".join(lines) + "\n"


def copy_meshes(urdf_path: Path, dest: Path) -> None:
    src = Path(str(importlib.metadata.distribution("example-robot-data").locate_file(MESH_REL)))
    dest.mkdir(parents=True, exist_ok=True)
    for mesh in MESH_OF.values():
        shutil.copyfile(src / f"{mesh}.stl", dest / f"{mesh}.stl")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=OUT_XML)
    ap.add_argument("--check", action="store_true", help="exit 1 if the committed file is stale")
    args = ap.parse_args(argv)
    urdf = find_urdf()
    text = generate(urdf)
    if args.check:
        same = args.out.is_file() and args.out.read_text() == text
        print(f"{args.out}: {'up to date' if same else 'STALE (run scripts/make_arm.py)'}")
        return 0 if same else 1
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    copy_meshes(urdf, args.out.parent / "assets" / "ur5")
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
