"""A meshcat scene of a robot and its dual geometry, written as a self-contained HTML file.

panda (or any robot) plays its default smooth trajectory, placed by batched dual FK, with
the joint screw axes, the Mozzi–Chasles axis of the end-effector displacement, the twist
axis, the end-effector frame from dual FK and from the Cayley-n integration of its twist,
the integrated path with markers where the branch changed, and a translucent Pinocchio
ghost. The page embeds meshcat's viewer and the meshes: open it in a browser, offline.
No server is started; with --png a headless Chromium renders a snapshot and is closed.

    python examples/meshcat_scene.py [OUT.html] [--robot panda] [--n 60] [--png OUT.png]

Without OUT.html the file goes to a new temporary directory.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from dualkin import viz
from dualkin.viz.transport import static_html


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("html", nargs="?", help="output HTML file (default: a temporary directory)")
    ap.add_argument("--robot", default="panda")
    ap.add_argument("--n", type=int, default=60, help="key frames of the animation")
    ap.add_argument("--cayley", type=int, default=3, help="order n of the Cayley-n coordinates")
    ap.add_argument("--png", help="also render a PNG with headless Chromium")
    args = ap.parse_args(argv)
    html = Path(args.html) if args.html else Path(tempfile.mkdtemp(prefix="dualkin-")) / (
        f"{args.robot}.html")
    with viz.view(args.robot, animate=True, n=args.n, cayley=args.cayley, html=html,
                  png=args.png) as v:
        for line in v.dual_geometry.summary():
            print(line)
        print(f"overlays: {', '.join(v.overlay_names)}")
    anim = static_html.scene_animation(static_html.read_scene_commands(html.read_text(encoding="utf-8")))
    frames = {len(a.frames) for a in anim.values()}
    print(f"meshcat_scene: wrote {html} ({html.stat().st_size / 1e6:.1f} MB, {len(anim)} animated"
          f" nodes, {frames.pop() if len(frames) == 1 else sorted(frames)} key frames)"
          + (f" and {args.png}" if args.png else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
