"""dualkin.viz — meshcat views of robots with dual-kinematics overlays (layer 5).

The only dualkin package that uses meshcat, and lazily: importing ``dualkin.viz`` imports
numpy and the standard library only; meshcat (and Pinocchio's ``pinocchio.visualize``,
which imports meshcat) load when a viewer, a robot or an overlay is made. ``import dualkin``
never imports this package.

Everything takes plain numpy: 4x4 homogeneous matrices, points, directions; robot poses
are per-joint placements (…, njoints, 4, 4) in Pinocchio's joint indexing (0 = universe),
from any forward kinematics.

The dual view (what ``dualkin view`` runs)::

    from dualkin.viz import view
    with view("panda", animate=True, n=60, html="panda.html", png="panda.png") as v:
        print("\n".join(v.scene.summary()))   # dual FK vs Pinocchio, Cayley-n switches, ...

:func:`compute_scene` gives the numbers (batched dual FK, joint screw axes, the
Mozzi–Chasles axis, the twist axis, the Cayley-n integration of the end-effector twist, the
Pinocchio ghost) as a :class:`DualScene`; :func:`draw_scene` draws one into a Viewer.

Building blocks::

    from dualkin.viz import Viewer, render_png, read_scene_commands
    with Viewer() as v:                        # meshcat server child process (ports 6000/7000+)
        robot = v.add_robot(model, visual_model)
        robot.set_joint_placements(oMi)        # (njoints, 4, 4)
        v.draw_screw_axis("j1", point, direction, pitch)
        v.animate(robot, oMi_traj, ee_placements=oMee)   # (T, njoints, 4, 4), (T, 4, 4)
        v.export_html("scene.html")            # self-contained, offline
    render_png("scene.html", "scene.png", 800, 600)      # headless Chromium

``Viewer(offline=True)`` builds the same scene without a server (HTML/PNG only);
``Viewer(viewer=FakeVisualizer())`` (``dualkin.viz.testing``) records it for tests.
"""

from .dualscene import (
    DEFAULT_SWITCH_MARGIN,
    DualScene,
    JointAxis,
    SwitchMarker,
    compute_scene,
    named_configuration,
    resolve_robot,
)
from .geometry import (
    as_rgba,
    color_int,
    frame_y_along,
    geometry_placements,
    line_foot,
    line_from_plucker,
    plucker_from_line,
    screw_from_twist,
)
from .protocol import VisualizerLike
from .render import (
    Browser,
    ChromiumNotFoundError,
    RenderError,
    find_chromium,
    read_png,
    render_png,
    render_png_cli,
    snapshot_url,
)
from .robot import RobotVisual, geometry_arrays
from .scene_html import (
    AnimatedNode,
    count_scene_commands,
    external_references,
    read_scene_commands,
    scene_animation,
    scene_objects,
    scene_properties,
    scene_transforms,
)
from .server import MeshcatServer, ServerError
from .trajectory import JointTrajectory, KeyframeTrajectory, SmoothSweep, as_trajectory
from .view import (
    HIDDEN_OVERLAYS,
    OVERLAY_COLORS,
    OVERLAYS,
    auto_camera,
    check_output_path,
    default_ee_frame,
    draw_scene,
    frame_placements,
    joint_screw_axes,
    pinocchio_placements,
    sweep,
    view,
)
from .viewer import OVERLAY_ROOT, ROBOT_ROOT, ExportError, Viewer

__all__ = [
    "DEFAULT_SWITCH_MARGIN",
    "HIDDEN_OVERLAYS",
    "OVERLAYS",
    "OVERLAY_COLORS",
    "OVERLAY_ROOT",
    "ROBOT_ROOT",
    "AnimatedNode",
    "Browser",
    "ChromiumNotFoundError",
    "DualScene",
    "ExportError",
    "JointAxis",
    "JointTrajectory",
    "KeyframeTrajectory",
    "MeshcatServer",
    "RenderError",
    "RobotVisual",
    "ServerError",
    "SmoothSweep",
    "SwitchMarker",
    "Viewer",
    "VisualizerLike",
    "as_rgba",
    "as_trajectory",
    "auto_camera",
    "check_output_path",
    "color_int",
    "compute_scene",
    "count_scene_commands",
    "default_ee_frame",
    "draw_scene",
    "external_references",
    "find_chromium",
    "frame_placements",
    "frame_y_along",
    "geometry_arrays",
    "geometry_placements",
    "joint_screw_axes",
    "line_foot",
    "line_from_plucker",
    "pinocchio_placements",
    "plucker_from_line",
    "read_png",
    "read_scene_commands",
    "render_png",
    "named_configuration",
    "render_png_cli",
    "resolve_robot",
    "scene_animation",
    "scene_objects",
    "scene_properties",
    "scene_transforms",
    "screw_from_twist",
    "snapshot_url",
    "sweep",
    "view",
]
