"""URDF of the hand, generated from ``simcore.hand_description`` (config/hand_model.yaml).

Root link ``palm``. Each body becomes a link whose frame sits on the joint that moves it (the
anchor, oriented like the body), so a revolute joint turns the link about the right point;
visuals, collisions and inertials carry the body's offset from that anchor. Capsules (radius,
cylinder length along local z) are drawn as a cylinder and two spheres. A universal joint (two
consecutive axes with the same parent and child: the thumb CMC) becomes two revolute joints with
a massless link ``<child>_<first axis>`` between them. Joint names are the 16 docs/design.md joints,
so robot_state_publisher can pose the model from ``/joint_states``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from .geometry import quaternion_matrix, rpy
from .results import attr, pose_of


def _origin(pos, rot) -> str:
    return ('<origin xyz="%.6g %.6g %.6g" rpy="%.6g %.6g %.6g"/>'
            % (*(float(v) for v in pos), *rpy(rot)))


def body_shape(body) -> tuple:
    """('box', (x, y, z) full extents) or ('capsule', (radius, length))."""
    shape = str(attr(body, "shape", default="box"))
    if shape == "capsule":
        radius = attr(body, "radius")
        length = attr(body, "length")
        if radius is None:
            radius, length = attr(body, "sizes", "size")[:2]
        return "capsule", (float(radius), float(length))
    size = attr(body, "size", "sizes")
    return "box", tuple(float(v) for v in size[:3])


def _inertia(body, shape, dims) -> tuple:
    mass = float(attr(body, "mass", default=0.0) or 0.0)
    given = attr(body, "inertia")
    if given is not None:
        given = np.asarray(given, dtype=float)
        if given.shape == (3, 3):   # full tensor about the centre of mass, body frame
            return mass, (given[0, 0], given[1, 1], given[2, 2], given[0, 1], given[0, 2], given[1, 2])
        if given.size >= 3:
            return mass, tuple(given.ravel()[:3]) + (0.0, 0.0, 0.0)
    if shape == "box":
        x, y, z = dims
        return mass, (mass * (y * y + z * z) / 12, mass * (x * x + z * z) / 12,
                      mass * (x * x + y * y) / 12, 0.0, 0.0, 0.0)
    r, h = dims  # capsule approximated by a cylinder of length h + 2r
    length = h + 2 * r
    side = mass * (3 * r * r + length * length) / 12
    return mass, (side, side, mass * r * r / 2, 0.0, 0.0, 0.0)


def _geometry(shape, dims, offset, rot, colour: str, collision: bool) -> list:
    out = []
    tag = "collision" if collision else "visual"
    material = "" if collision else f'<material name="{colour}"/>'
    if shape == "box":
        out.append(f'<{tag}>{_origin(offset, rot)}<geometry><box size="%.6g %.6g %.6g"/></geometry>'
                   % dims + f'{material}</{tag}>')
        return out
    r, h = dims
    out.append(f'<{tag}>{_origin(offset, rot)}<geometry><cylinder radius="{r:.6g}" '
               f'length="{h:.6g}"/></geometry>{material}</{tag}>')
    for sign in (-1.0, 1.0):
        end = np.asarray(offset) + rot @ np.array([0.0, 0.0, sign * h / 2])
        out.append(f'<{tag}>{_origin(end, rot)}<geometry><sphere radius="{r:.6g}"/></geometry>'
                   f'{material}</{tag}>')
    return out


@dataclass(frozen=True)
class UrdfLink:
    """A URDF link: ``body`` (a hand_description body) or None for the massless link between
    a universal joint's two axes; ``body_in_link`` = (offset, rotation) of the body in the
    link frame; ``frame`` = (position, rotation) of the link in the description's rest pose."""

    name: str
    body: Any
    body_in_link: tuple
    frame: tuple


@dataclass(frozen=True)
class UrdfJoint:
    """A revolute URDF joint; ``origin`` = (position, rotation) of the child link frame in the
    parent's at angle 0; ``axis`` in the child link frame (unit); ``source`` the description's
    joint."""

    name: str
    parent: str
    child: str
    origin: tuple
    axis: np.ndarray
    source: Any


def kinematic_tree(description) -> tuple[list, list]:
    """(links, joints) of the URDF of ``simcore.hand_description(cfg)``, root link first."""
    bodies = list(attr(description, "bodies"))
    body_names = [str(attr(b, "name")) for b in bodies]

    def body_name(ref):
        return body_names[ref] if isinstance(ref, (int, np.integer)) else str(ref)

    poses = {}
    for b in bodies:
        pos, quat = pose_of(attr(b, "pose", default=None) or
                            (attr(b, "position", default=(0, 0, 0)),
                             attr(b, "orientation", default=(0, 0, 0, 1))))
        poses[str(attr(b, "name"))] = (np.asarray(pos), quaternion_matrix(quat))

    # link frames: palm at its body pose; other bodies at their (first) joint anchor
    link_frame = {body_names[0]: poses[body_names[0]]}
    chains = {}   # child -> list of joints moving it (1, or 2 for a universal joint)
    for j in list(attr(description, "joints", "axes")):
        chains.setdefault(body_name(attr(j, "child")), []).append(j)
    for child, chain in chains.items():
        anchor = np.asarray([float(v) for v in attr(chain[0], "anchor")])
        link_frame[child] = (anchor, poses[child][1])

    links = []
    for b in bodies:
        name = str(attr(b, "name"))
        frame_pos, frame_rot = link_frame.get(name, poses[name])
        body_pos, body_rot = poses[name]
        body_in_link = (frame_rot.T @ (body_pos - frame_pos), frame_rot.T @ body_rot)
        links.append(UrdfLink(name, b, body_in_link, (frame_pos, frame_rot)))
    joints = []
    for child, chain in chains.items():
        parent = body_name(attr(chain[0], "parent"))
        parent_pos, parent_rot = link_frame[parent]
        child_pos, child_rot = link_frame[child]
        names = [parent] + [f"{child}_{attr(j, 'name')}" for j in chain[:-1]] + [child]
        for k, j in enumerate(chain):
            if k == 0:
                origin = (parent_rot.T @ (child_pos - parent_pos), parent_rot.T @ child_rot)
            else:  # universal joint: second axis at the same point
                origin = (np.zeros(3), np.eye(3))
            if k < len(chain) - 1:  # the massless link between the two axes
                links.append(UrdfLink(names[k + 1], None, None, (child_pos, child_rot)))
            axis = child_rot.T @ np.asarray([float(v) for v in attr(j, "axis")])
            joints.append(UrdfJoint(str(attr(j, "name")), names[k], names[k + 1], origin,
                                    axis / (np.linalg.norm(axis) or 1.0), j))
    return links, joints


def generate_urdf(description, name: str = "hand_grip_hand") -> str:
    """URDF text of the hand from ``simcore.hand_description(cfg)``."""
    links, joints = kinematic_tree(description)
    root = links[0].name
    lines = [f'<?xml version="1.0"?>', f'<robot name={quoteattr(name)}>',
             '<material name="skin"><color rgba="0.93 0.76 0.62 1"/></material>',
             '<material name="palm"><color rgba="0.85 0.66 0.52 1"/></material>']
    for link in links:
        if link.body is None:
            continue
        shape, dims = body_shape(link.body)
        offset, rel_rot = link.body_in_link
        mass, (ixx, iyy, izz, ixy, ixz, iyz) = _inertia(link.body, shape, dims)
        colour = "palm" if link.name == root else "skin"
        lines.append(f'<link name={quoteattr(link.name)}>')
        lines.append(f'<inertial>{_origin(offset, rel_rot)}<mass value="{mass:.6g}"/>'
                     f'<inertia ixx="{ixx:.6g}" ixy="{ixy:.6g}" ixz="{ixz:.6g}" iyy="{iyy:.6g}" '
                     f'iyz="{iyz:.6g}" izz="{izz:.6g}"/></inertial>')
        lines += _geometry(shape, dims, offset, rel_rot, colour, collision=False)
        lines += _geometry(shape, dims, offset, rel_rot, colour, collision=True)
        lines.append('</link>')

    massless = {link.name for link in links if link.body is None}
    for joint in joints:
        if joint.child in massless:
            lines.append(f'<link name={quoteattr(joint.child)}/>')
        j = joint.source
        effort = float(attr(j, "max_torque", "effort", default=1.0) or 1.0)
        lines.append(
            f'<joint name={quoteattr(joint.name)} type="revolute">'
            f'<parent link={quoteattr(joint.parent)}/><child link={quoteattr(joint.child)}/>'
            f'{_origin(*joint.origin)}<axis xyz="%.6g %.6g %.6g"/>' % tuple(joint.axis)
            + f'<limit lower="{float(attr(j, "lower")):.6g}" upper="{float(attr(j, "upper")):.6g}" '
              f'effort="{effort:.6g}" velocity="20"/></joint>')
    lines.append('</robot>')
    return "\n".join(lines) + "\n"
