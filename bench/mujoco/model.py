"""Build the MuJoCo model of the shipped biped URDF and check it against the URDF itself.

MuJoCo's URDF importer welds the root link to the world (the trunk has no joint), so this
script disables `fusestatic`, gives the trunk a free joint, takes every inertia from the file
(`inertiafromgeom="false"`, `balanceinertia="false"`) and switches MuJoCo's own contacts off on
the foot spheres (contype = conaffinity = 0). A second variant keeps MuJoCo's soft contacts
(floor plane + the same 8 spheres) for context.

The checks compare the compiled MuJoCo model with an independent reading of the URDF
(xml.etree): total mass, every body's mass, mass centre and full inertia tensor, every joint's
axis, limits and effort, and every sole sphere's centre and radius. Any mismatch raises.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import mujoco
import numpy as np

JOINT_NAMES = [
    f"{side}_{j}"
    for side in ("l", "r")
    for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")
]


@dataclass
class UrdfLink:
    mass: float
    com: np.ndarray
    inertia: np.ndarray  # 3x3 in the link frame (URDF inertial rpy is 0 in the shipped file)
    spheres: list = field(default_factory=list)  # (name, centre xyz, radius)


def _vec(s: str | None, default=(0.0, 0.0, 0.0)) -> np.ndarray:
    return np.array([float(x) for x in s.split()]) if s else np.array(default, dtype=float)


def read_urdf(path: str):
    """Independent URDF reading: links (mass, COM, inertia, sphere collisions) and joints."""
    root = ET.parse(path).getroot()
    links: dict[str, UrdfLink] = {}
    for ln in root.findall("link"):
        inert = ln.find("inertial")
        if inert is None:
            raise ValueError(f"link {ln.get('name')} has no <inertial>")
        org = inert.find("origin")
        if org is not None and np.any(_vec(org.get("rpy")) != 0.0):
            raise ValueError(f"link {ln.get('name')}: inertial rpy != 0 not handled by the check")
        i = inert.find("inertia").attrib
        tensor = np.array(
            [
                [float(i["ixx"]), float(i["ixy"]), float(i["ixz"])],
                [float(i["ixy"]), float(i["iyy"]), float(i["iyz"])],
                [float(i["ixz"]), float(i["iyz"]), float(i["izz"])],
            ]
        )
        link = UrdfLink(
            mass=float(inert.find("mass").get("value")),
            com=_vec(org.get("xyz")) if org is not None else np.zeros(3),
            inertia=tensor,
        )
        for col in ln.findall("collision"):
            sph = col.find("geometry/sphere")
            if sph is None:
                continue
            co = col.find("origin")
            link.spheres.append(
                (col.get("name"), _vec(co.get("xyz")) if co is not None else np.zeros(3), float(sph.get("radius")))
            )
        links[ln.get("name")] = link
    joints = {}
    for jt in root.findall("joint"):
        lim = jt.find("limit")
        joints[jt.get("name")] = dict(
            type=jt.get("type"),
            parent=jt.find("parent").get("link"),
            child=jt.find("child").get("link"),
            axis=_vec(jt.find("axis").get("xyz") if jt.find("axis") is not None else None, (1, 0, 0)),
            lower=float(lim.get("lower")),
            upper=float(lim.get("upper")),
            effort=float(lim.get("effort")),
        )
    return links, joints


def build_spec(urdf_path: str, dt: float, own_contacts: bool, mu: float) -> mujoco.MjSpec:
    """MjSpec of the URDF with a free trunk joint; Hertz variant (contacts off) or MuJoCo-contact variant."""
    spec = mujoco.MjSpec.from_file(urdf_path)
    spec.compiler.fusestatic = False  # otherwise the jointless trunk is merged into the world
    spec.compiler.inertiafromgeom = mujoco.mjtInertiaFromGeom.mjINERTIAFROMGEOM_FALSE
    spec.compiler.balanceinertia = False
    # The URDF parser has already dropped the <visual> shapes; keep discardvisual off from here
    # on, or the contype = conaffinity = 0 sole spheres would be taken for visuals and dropped.
    if any(g.type != mujoco.mjtGeom.mjGEOM_SPHERE for g in spec.geoms):
        raise RuntimeError("unexpected non-sphere geom in the URDF import")
    spec.compiler.discardvisual = False
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER  # semi-implicit Euler, like rapier
    spec.option.gravity = [0.0, 0.0, -9.81]
    trunk = spec.body("trunk")
    if trunk is None:
        raise RuntimeError("URDF has no link 'trunk'")
    trunk.add_freejoint(name="root")
    for g in spec.geoms:
        if own_contacts:
            g.contype, g.conaffinity = 1, 2  # spheres touch the floor only, never each other
            g.friction = [mu, 0.005, 0.0001]
        else:
            g.contype, g.conaffinity = 0, 0
    if own_contacts:
        spec.worldbody.add_geom(
            name="floor",
            type=mujoco.mjtGeom.mjGEOM_PLANE,
            size=[0.0, 0.0, 1.0],
            contype=2,
            conaffinity=1,
            friction=[mu, 0.005, 0.0001],
        )
    return spec


def _body_inertia_world(m: mujoco.MjModel, b: int) -> np.ndarray:
    """Full inertia tensor of body b about its COM, expressed in the body frame."""
    rot = np.zeros(9)
    mujoco.mju_quat2Mat(rot, m.body_iquat[b])
    rot = rot.reshape(3, 3)
    return rot @ np.diag(m.body_inertia[b]) @ rot.T


def check_model(m: mujoco.MjModel, urdf_path: str, expect_mass: float = 81.3) -> dict:
    """Compare the compiled model with the URDF; raise on any mismatch; return a summary."""
    links, joints = read_urdf(urdf_path)
    tol = 1e-9
    problems = []
    total = mujoco.mj_getTotalmass(m)
    urdf_total = sum(l.mass for l in links.values())
    if abs(total - urdf_total) > tol or abs(total - expect_mass) > 1e-6:
        problems.append(f"total mass {total} (URDF sum {urdf_total}, expected {expect_mass})")
    nsph = 0
    for name, ul in links.items():
        b = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0:
            problems.append(f"body {name} missing")
            continue
        if abs(m.body_mass[b] - ul.mass) > tol:
            problems.append(f"{name}: mass {m.body_mass[b]} vs {ul.mass}")
        if np.abs(m.body_ipos[b] - ul.com).max() > tol:
            problems.append(f"{name}: com {m.body_ipos[b]} vs {ul.com}")
        if np.abs(_body_inertia_world(m, b) - ul.inertia).max() > 1e-9:
            problems.append(f"{name}: inertia {_body_inertia_world(m, b)} vs {ul.inertia}")
        for sname, c, r in ul.spheres:
            gid = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, sname)
            if gid < 0 or m.geom_bodyid[gid] != b:
                problems.append(f"sphere {sname} missing or on the wrong body")
                continue
            nsph += 1
            if m.geom_type[gid] != mujoco.mjtGeom.mjGEOM_SPHERE:
                problems.append(f"{sname}: not a sphere")
            if np.abs(m.geom_pos[gid] - c).max() > tol or abs(m.geom_size[gid][0] - r) > tol:
                problems.append(f"{sname}: pos {m.geom_pos[gid]} r {m.geom_size[gid][0]} vs {c} {r}")
    trunk = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "trunk")
    if m.body_jntnum[trunk] != 1 or m.jnt_type[m.body_jntadr[trunk]] != mujoco.mjtJoint.mjJNT_FREE:
        problems.append("trunk has no free joint")
    for jn in JOINT_NAMES:
        uj = joints[jn]
        j = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, jn)
        if j < 0:
            problems.append(f"joint {jn} missing")
            continue
        if np.abs(m.jnt_axis[j] - uj["axis"]).max() > tol:
            problems.append(f"{jn}: axis {m.jnt_axis[j]} vs {uj['axis']}")
        if abs(m.jnt_range[j][0] - uj["lower"]) > tol or abs(m.jnt_range[j][1] - uj["upper"]) > tol:
            problems.append(f"{jn}: range {m.jnt_range[j]}")
        if abs(m.jnt_actfrcrange[j][1] - uj["effort"]) > tol:
            problems.append(f"{jn}: effort {m.jnt_actfrcrange[j]} vs {uj['effort']}")
        if m.dof_damping[m.jnt_dofadr[j]] != 0 or m.dof_armature[m.jnt_dofadr[j]] != 0:
            problems.append(f"{jn}: damping/armature not zero")
    if m.nv != 18 or m.nq != 19:
        problems.append(f"nq {m.nq} nv {m.nv} (expected 19/18)")
    if nsph != 8:
        problems.append(f"{nsph} sole spheres found (expected 8)")
    if problems:
        raise RuntimeError("MuJoCo model does not match the URDF:\n  " + "\n  ".join(problems))
    return dict(total_mass=total, nbody=m.nbody - 1, nq=m.nq, nv=m.nv, spheres=nsph)


def sphere_world_positions(m: mujoco.MjModel, qpos: np.ndarray) -> dict:
    """World centres of the 8 sole spheres at configuration qpos (forward kinematics)."""
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_kinematics(m, d)
    out = {}
    for g in range(m.ngeom):
        if m.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:
            out[m.geom(g).name] = d.geom_xpos[g].copy()
    return out


def fk_check(m: mujoco.MjModel) -> list[str]:
    """At q = 0 with the trunk origin at z = 0.7, the soles must lie at z = 0.7 - 0.6 - 0.10 = 0
    and the sphere centres 0.09 m either side of the mid-hip line (URDF geometry)."""
    q = np.zeros(m.nq)
    q[2] = 0.7
    q[3] = 1.0
    pos = sphere_world_positions(m, q)
    lines = []
    for name, c in pos.items():
        side = 1.0 if name.startswith("l_") else -1.0
        ex = 0.13 if "toe" in name else -0.10
        ey = side * 0.09 + (0.06 if name.endswith("_left") else -0.06)
        ez = 0.7 - 0.30 - 0.30 - 0.08
        err = float(np.abs(c - np.array([ex, ey, ez])).max())
        if err > 1e-12:
            raise RuntimeError(f"sphere {name} at {c}, expected {(ex, ey, ez)}")
        lines.append(f"{name}: ({c[0]:+.3f}, {c[1]:+.3f}, {c[2]:+.3f})")
    return lines


def write_models(urdf_path: str, out_dir: str, dt: float, mu: float) -> dict:
    """Write hertz.xml (contacts off) and mjcontact.xml; check both after reloading from XML."""
    paths = {}
    for variant, own in (("hertz", False), ("mjcontact", True)):
        spec = build_spec(urdf_path, dt, own, mu)
        spec.compile()
        xml = spec.to_xml()
        p = f"{out_dir}/{variant}.xml"
        with open(p, "w") as f:
            f.write(xml)
        m = mujoco.MjModel.from_xml_path(p)  # check exactly what the C driver will load
        summary = check_model(m, urdf_path)
        summary["fk"] = fk_check(m)
        paths[variant] = (p, summary)
    return paths


if __name__ == "__main__":
    import sys

    res = write_models(sys.argv[1] if len(sys.argv) > 1 else "assets/huang2001_biped.urdf", "/tmp", 0.001, 0.8)
    for k, (p, s) in res.items():
        print(k, p, {kk: v for kk, v in s.items() if kk != "fk"})
        print("\n".join(s["fk"]))
