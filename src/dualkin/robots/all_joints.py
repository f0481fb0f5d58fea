"""A programmatic ``pin.Model`` that chains every joint type Pinocchio 4.1 has.

The main chain (joint ids 1..24, each the child of the previous one) holds one joint of
each type, named after its type (``JointModel.shortname()`` without ``JointModel``):

    RX RY RZ RevoluteUnaligned RUBX RUBY RUBZ RevoluteUnboundedUnaligned
    PX PY PZ PrismaticUnaligned HX HY HZ HelicalUnaligned
    FreeFlyer Spherical SphericalZYX Planar Translation Universal Ellipsoid
    Composite (RX, PY, SphericalZYX inside, each with its own placement)

Two mimic joints branch off the chain (ids 25, 26), so the model is a tree:

    Mimic_RX                    child of RevoluteUnaligned, q = -1.7 q[RX] + 0.4
    Mimic_PrismaticUnaligned    child of HelicalUnaligned, q = 2.5 q[PrismaticUnaligned] - 0.05

Joint placements are fixed pseudo-random rigid motions (seeded), bodies have
non-trivial inertias. Some joints are bounded, some are left unbounded on purpose
(Pinocchio's default ±DBL_MAX limits) so that samplers meet both cases. Frames: one
JOINT and one BODY frame per joint (as the URDF parser makes) plus OP_FRAMEs
``op_RevoluteUnaligned`` and ``op_FreeFlyer`` (non-identity placements), ``op_Planar``
(identity) and ``ee`` (non-identity, on Composite, the end of the main chain).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

#: Every joint type in ``all_joints_model()``, as ``JointModel.shortname()`` strings.
ALL_JOINT_TYPES: frozenset[str] = frozenset(
    "JointModel" + s
    for s in (
        "RX RY RZ RevoluteUnaligned RUBX RUBY RUBZ RevoluteUnboundedUnaligned "
        "PX PY PZ PrismaticUnaligned HX HY HZ HelicalUnaligned "
        "FreeFlyer Spherical SphericalZYX Planar Translation Universal Ellipsoid "
        "Composite Mimic"
    ).split()
)

#: Default end-effector frame of ``all_joints_model()``.
END_EFFECTOR = "ee"

#: (name of the mimicking joint, name of the mimicked joint, scaling, offset, parent)
MIMICS = (
    ("Mimic_RX", "RX", -1.7, 0.4, "RevoluteUnaligned"),
    ("Mimic_PrismaticUnaligned", "PrismaticUnaligned", 2.5, -0.05, "HelicalUnaligned"),
)

_SEED = 20240611
_INF = None  # marker: keep Pinocchio's default (unbounded, ±DBL_MAX) limits
_CS = 1.01  # Pinocchio's URDF parser bound on (cos, sin) and quaternion coordinates


def _unit(*v: float) -> np.ndarray:
    a = np.array(v, dtype=np.float64)
    return a / np.linalg.norm(a)


def _revolute_unbounded_unaligned(axis: np.ndarray):
    """A RevoluteUnboundedUnaligned joint model about ``axis``.

    Pinocchio 4.1's Python ``JointModelRevoluteUnboundedUnaligned()`` takes no axis (its
    default is e_x, the same motion as RUBX), so the joint is taken from a one-joint URDF
    string, where the parser builds it with the requested axis.
    """
    x, y, z = (float(c) for c in axis)
    urdf = (
        '<robot name="rubu"><link name="a"/><link name="b"/>'
        '<joint name="j" type="continuous"><parent link="a"/><child link="b"/>'
        f'<axis xyz="{x!r} {y!r} {z!r}"/></joint></robot>'
    )
    jmodel = pin.buildModelFromXML(urdf).joints[1]
    if jmodel.shortname() != "JointModelRevoluteUnboundedUnaligned":
        raise AssertionError(f"URDF continuous joint gave {jmodel.shortname()}")
    return jmodel


def _placement(gen: np.random.Generator) -> pin.SE3:
    axis = _unit(*gen.standard_normal(3))
    angle = gen.uniform(0.3, 2.5)
    return pin.SE3(pin.exp3(angle * axis), gen.uniform(-0.3, 0.3, 3))


def _inertia(gen: np.random.Generator) -> pin.Inertia:
    mass = gen.uniform(0.2, 2.0)
    lever = gen.uniform(-0.05, 0.05, 3)
    a = gen.uniform(-0.1, 0.1, (3, 3))
    return pin.Inertia(mass, lever, a @ a.T + 0.005 * np.eye(3))


def _chain() -> list[tuple[str, object, object]]:
    """(name, joint model, (lower, upper) limits or _INF) for the main chain."""
    pi = np.pi
    composite = pin.JointModelComposite(
        pin.JointModelRX(), pin.SE3(pin.exp3(np.array([0.2, -0.1, 0.3])), np.array([0.0, 0.05, 0]))
    )
    composite.addJoint(
        pin.JointModelPY(), pin.SE3(pin.exp3(np.array([-0.4, 0.3, 0.1])), np.array([0.1, 0, 0.02]))
    )
    composite.addJoint(
        pin.JointModelSphericalZYX(),
        pin.SE3(pin.exp3(np.array([0.5, 0.2, -0.6])), np.array([0.0, -0.03, 0.07])),
    )
    return [
        ("RX", pin.JointModelRX(), ([-1.2], [2.0])),
        ("RY", pin.JointModelRY(), ([-3.0], [0.5])),
        ("RZ", pin.JointModelRZ(), _INF),
        (
            "RevoluteUnaligned",
            pin.JointModelRevoluteUnaligned(_unit(0.3, 0.5, 0.81)),
            ([-2.0], [2.0]),
        ),
        ("RUBX", pin.JointModelRUBX(), ([-_CS] * 2, [_CS] * 2)),
        ("RUBY", pin.JointModelRUBY(), ([-_CS] * 2, [_CS] * 2)),
        ("RUBZ", pin.JointModelRUBZ(), _INF),
        (
            "RevoluteUnboundedUnaligned",
            _revolute_unbounded_unaligned(_unit(-0.48, 0.6, 0.64)),
            ([-_CS] * 2, [_CS] * 2),
        ),
        ("PX", pin.JointModelPX(), ([-0.2], [0.3])),
        ("PY", pin.JointModelPY(), _INF),
        ("PZ", pin.JointModelPZ(), ([0.0], [0.5])),
        (
            "PrismaticUnaligned",
            pin.JointModelPrismaticUnaligned(_unit(0.36, 0.48, 0.8)),
            ([-0.1], [0.1]),
        ),
        ("HX", pin.JointModelHX(0.05), ([-1.0], [1.0])),
        ("HY", pin.JointModelHY(-0.1), _INF),
        ("HZ", pin.JointModelHZ(0.2), ([-2.0], [2.0])),
        (
            "HelicalUnaligned",
            pin.JointModelHelicalUnaligned(_unit(0.6, 0.0, 0.8), 0.15),
            ([-1.5], [0.5]),
        ),
        ("FreeFlyer", pin.JointModelFreeFlyer(), ([-0.5] * 3 + [-_CS] * 4, [0.5] * 3 + [_CS] * 4)),
        ("Spherical", pin.JointModelSpherical(), ([-_CS] * 4, [_CS] * 4)),
        ("SphericalZYX", pin.JointModelSphericalZYX(), ([-pi, -pi / 2, -pi], [pi, pi / 2, pi])),
        ("Planar", pin.JointModelPlanar(), ([-0.5, -0.5, -_CS, -_CS], [0.5, 0.5, _CS, _CS])),
        ("Translation", pin.JointModelTranslation(), _INF),
        (
            "Universal",
            pin.JointModelUniversal(_unit(0.36, 0.48, 0.8), _unit(0.8, -0.6, 0.0)),
            ([-1.5, -1.0], [1.5, 1.0]),
        ),
        ("Ellipsoid", pin.JointModelEllipsoid(0.1, 0.2, 0.15), _INF),
        ("Composite", composite, ([-1.0, -0.2, -1.0, -0.5, -2.0], [1.0, 0.2, 1.0, 0.5, 2.0])),
    ]


def _add(model, gen, parent, jmodel, name, limits) -> int:
    placement = _placement(gen)
    if limits is _INF:
        jid = model.addJoint(parent, jmodel, placement, name)
    else:
        lower, upper = (np.asarray(x, dtype=np.float64) for x in limits)
        nv = jmodel.nv
        jid = model.addJoint(
            parent, jmodel, placement, name, np.full(nv, 50.0), np.full(nv, 5.0), lower, upper
        )
    joint_frame = model.addJointFrame(jid, model.getFrameId(model.names[parent]) if parent else 0)
    inertia = _inertia(gen)
    model.appendBodyToJoint(jid, inertia, pin.SE3.Identity())
    model.addBodyFrame(name + "_body", jid, pin.SE3.Identity(), joint_frame)
    return jid


def all_joints_model() -> pin.Model:
    """Build the every-joint-type model described in the module docstring.

    Deterministic: two calls give identical models. ``nq``/``nv`` follow from the
    joint types (Mimic joints add no coordinates). Raises nothing on a working
    Pinocchio 4.1.
    """
    gen = np.random.default_rng(_SEED)
    model = pin.Model()
    model.name = "all_joints"
    parent = 0
    for name, jmodel, limits in _chain():
        parent = _add(model, gen, parent, jmodel, name, limits)
    for name, target, scaling, offset, parent_name in MIMICS:
        mimicked = model.joints[model.getJointId(target)]
        jmodel = pin.JointModelMimic(mimicked, scaling, offset)
        _add(model, gen, model.getJointId(parent_name), jmodel, name, _INF)

    def op(name, joint_name, placement):
        jid = model.getJointId(joint_name)
        frame = pin.Frame(
            name, jid, model.getFrameId(joint_name), placement, pin.FrameType.OP_FRAME
        )
        model.addFrame(frame, False)

    op("op_RevoluteUnaligned", "RevoluteUnaligned", _placement(gen))
    op("op_FreeFlyer", "FreeFlyer", _placement(gen))
    op("op_Planar", "Planar", pin.SE3.Identity())
    op(END_EFFECTOR, "Composite", _placement(gen))
    return model


def all_joints_geometry(model: pin.Model) -> pin.GeometryModel:
    """Primitive visual/collision geometry for ``all_joints_model()``.

    A sphere (radius 2 cm) at every joint and a thin box from each joint towards each
    of its children, attached to the body frames. Needs coal (shipped with pin).
    """
    import coal  # only needed for geometry; ships with pin

    geom = pin.GeometryModel()
    for jid in range(1, model.njoints):
        name = model.names[jid]
        frame = model.getFrameId(name + "_body")
        geom.addGeometryObject(
            pin.GeometryObject(f"{name}_sphere", jid, frame, pin.SE3.Identity(), coal.Sphere(0.02))
        )
        for child in model.children[jid]:
            offset = np.asarray(model.jointPlacements[child].translation)
            length = float(np.linalg.norm(offset))
            if length < 1e-6:
                continue
            z = offset / length
            # rotation taking e_z to z (Rodrigues; z != -e_z up to measure zero)
            axis = np.cross([0.0, 0.0, 1.0], z)
            s, c = np.linalg.norm(axis), z[2]
            R = np.eye(3) if s < 1e-9 else pin.exp3(axis / s * np.arctan2(s, c))
            placement = pin.SE3(R, offset / 2)
            obj = pin.GeometryObject(
                f"{name}_to_{model.names[child]}",
                jid,
                frame,
                placement,
                coal.Box(0.01, 0.01, length),
            )
            geom.addGeometryObject(obj)
    return geom
