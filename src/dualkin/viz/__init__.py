"""dualkin.viz — meshcat views of robots with dual-kinematics overlays (layer 5).

The only dualkin package that uses meshcat, and lazily: importing ``dualkin.viz`` imports
numpy and the standard library only; meshcat (and Pinocchio's ``pinocchio.visualize``,
which imports meshcat) load when a viewer, a robot or an overlay is made. ``import dualkin``
never imports this package.

The dual view (what ``dualkin view`` runs)::

    from dualkin.viz import view
    with view("panda", animate=True, n=60, html="panda.html", png="panda.png") as v:
        print("\\n".join(v.dual_geometry.summary()))  # dual FK vs Pinocchio, Cayley-n, ...

In Jupyter, a cell ending with the Viewer shows the scene inline (``v.notebook_html()``).

Three sub-packages, one job each:

* :mod:`dualkin.viz.app` — the dual view: :func:`compute_dual_geometry` gives the numbers
  (batched dual FK, joint screw axes, the Mozzi–Chasles axis, the twist axis, the Cayley-n
  integration of the end-effector twist, the Pinocchio ghost) as a :class:`DualGeometry`,
  all from dualkin's public API; :func:`draw_dual_geometry` draws one; :func:`view` does
  both, frames the robot and writes HTML/PNG. The trajectories it animates
  (``SmoothSweep``, ``KeyframeTrajectory``) are :mod:`dualkin.bridge.trajectory`'s.
* :mod:`dualkin.viz.scene` — building a meshcat scene from plain numpy: the
  :class:`Viewer` (robots, overlays, animation, camera framing, ground grid),
  :class:`RobotVisual`, overlay primitives, colours and meshes.
* :mod:`dualkin.viz.transport` — where a scene goes: a meshcat server child process
  (:class:`MeshcatServer`), an in-process recorder (offline scenes), the self-contained
  static page and its commands, PNGs from headless Chromium (:func:`render_png`,
  :class:`Browser`).

Building blocks::

    from dualkin.viz import Viewer, render_png
    with Viewer() as v:                        # meshcat server child process (ports 6000/7000+)
        robot = v.add_robot(model, visual_model)
        robot.set_joint_placements(oMi)        # (njoints, 4, 4), from any FK
        v.draw_screw_axis("j1", point, direction, pitch)
        v.animate(robot, oMi_traj, ee_placements=oMee)   # (T, njoints, 4, 4), (T, 4, 4)
        v.frame(robot.bounding_points(oMi_traj))          # camera on the robot, ground grid
        v.export_html("scene.html")            # self-contained, offline
    render_png("scene.html", "scene.png", 800, 600)      # headless Chromium

``Viewer(offline=True)`` builds the same scene without a server (HTML/PNG only);
``Viewer(viewer=FakeVisualizer())`` (:mod:`dualkin.viz.testing`) records it for tests.
"""

from .app.draw import OVERLAY_COLORS, OVERLAYS, draw_dual_geometry
from .app.dual_geometry import DualGeometry, JointAxis, SwitchMarker, compute_dual_geometry
from .app.view import view
from .scene.camera import Camera, frame_points
from .scene.robot import RobotVisual
from .scene.viewer import ExportError, Viewer
from .transport.png import Browser, ChromiumNotFoundError, RenderError, render_png
from .transport.server import MeshcatServer, ServerError

__all__ = [
    "OVERLAYS",
    "OVERLAY_COLORS",
    "Browser",
    "Camera",
    "ChromiumNotFoundError",
    "DualGeometry",
    "ExportError",
    "JointAxis",
    "MeshcatServer",
    "RenderError",
    "RobotVisual",
    "ServerError",
    "SwitchMarker",
    "Viewer",
    "compute_dual_geometry",
    "draw_dual_geometry",
    "frame_points",
    "render_png",
    "view",
]
