"""URDF ``<mimic>`` tags applied to an already built ``pin.Model``.

Pinocchio 4.1 builds mimic joints itself with ``pin.buildModelFromUrdf(path, mimic=True)``
(and ``(path, root_joint, mimic=True)``); ``example_robot_data.load`` has no mimic
option, so for example robots the tags are applied afterwards with
``pin.transformJointIntoMimic(model, id_mimicked, id_mimicking, scaling, offset)``,
which keeps everything the example-robot loader did to the model (SRDF limits,
free-flyer limits, placements). Both routes give identical models (checked on every
example robot where the parser succeeds).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class MimicTag:
    """``joint`` follows ``mimicked``: q[joint] = multiplier * q[mimicked] + offset."""

    joint: str
    mimicked: str
    multiplier: float
    offset: float


def urdf_mimic_tags(path: str | Path) -> list[MimicTag]:
    """Every ``<joint><mimic .../></joint>`` of the URDF file ``path``, in file order."""
    root = ET.parse(str(path)).getroot()
    tags = []
    for joint in root.iter("joint"):
        tag = joint.find("mimic")
        if tag is None:
            continue
        tags.append(
            MimicTag(
                joint=joint.get("name", ""),
                mimicked=tag.get("joint", ""),
                multiplier=float(tag.get("multiplier", "1")),
                offset=float(tag.get("offset", "0")),
            )
        )
    return tags


def _remap_reference_configurations(old: pin.Model, new: pin.Model) -> None:
    """Drop the coordinates of joints that became mimic from ``new``'s reference configs.

    ``transformJointIntoMimic`` copies ``referenceConfigurations`` unchanged (still of
    size ``old.nq``).
    """
    blocks = [
        (old.joints[i].idx_q, new.joints[i].idx_q, new.joints[i].nq)
        for i in range(1, new.njoints)
        if new.joints[i].nq > 0
    ]
    entries = [(e.key(), np.array(e.data())) for e in old.referenceConfigurations]
    for key, q_old in entries:
        if q_old.shape != (old.nq,):
            continue
        q_new = np.zeros(new.nq)
        for i_old, i_new, nq in blocks:
            q_new[i_new : i_new + nq] = q_old[i_old : i_old + nq]
        new.referenceConfigurations[key] = q_new


def apply_urdf_mimic(model: pin.Model, path: str | Path, *, robot: str = "") -> pin.Model:
    """Return a copy of ``model`` in which the URDF ``path``'s mimic tags are mimic joints.

    Tags whose mimicking joint is not a joint of ``model`` (a fixed joint, or a joint cut
    away by a reduced model) are skipped. Raises ``ValueError`` if a mimicking joint is in
    the model but the joint it mimics is not, or if the mimicked joint comes after the
    mimicking one in Pinocchio's joint order (Pinocchio 4.1 requires
    ``id_mimicked < id_mimicking``; its own URDF parser fails on such files too).
    """
    label = f"robot {robot!r}: " if robot else ""
    result = model
    for tag in urdf_mimic_tags(path):
        if not result.existJointName(tag.joint):
            continue
        if not result.existJointName(tag.mimicked):
            raise ValueError(
                f"{label}mimic joint {tag.joint!r} mimics {tag.mimicked!r}, which is not a "
                f"joint of the model (file {path})"
            )
        i_mimicked, i_mimicking = result.getJointId(tag.mimicked), result.getJointId(tag.joint)
        if result.joints[i_mimicking].shortname() == "JointModelMimic":
            continue  # already a mimic joint (model built with mimic=True)
        if i_mimicked >= i_mimicking:
            raise ValueError(
                f"{label}mimic joint {tag.joint!r} (id {i_mimicking}) mimics {tag.mimicked!r} "
                f"(id {i_mimicked}); Pinocchio 4.1 needs the mimicked joint to come first "
                f"(file {path})"
            )
        previous = result
        result = pin.transformJointIntoMimic(
            previous, i_mimicked, i_mimicking, tag.multiplier, tag.offset
        )
        _remap_reference_configurations(previous, result)
    return result
