"""Replay a recording in PyBullet: PNG snapshot and animated GIF with TinyRenderer
(no display needed), or the GUI.

The pictures of an assembly, the person's (a replay's snapshot) and the
robot's (:meth:`vrdemo.sim.robot.world.RobotWorld.image`), are taken with one
camera, :func:`picture_camera`, and rendered by :func:`render_picture`, so
the two can be laid side by side and compared.
"""
from __future__ import annotations

import functools
import gzip
import json
import math
import time
from pathlib import Path

import numpy as np

from ...reasoner.geometry import unity_quat_to_flu, unity_to_flu
from ..robot.perception import Camera
from ..scene.spec import Table
from .bullet import TABLE_THICKNESS
from .engine import bullet_client, pybullet

__all__ = ["replay", "read_frames", "picture_camera", "render_picture", "DEFAULT_TABLE",
           "PICTURE_WIDTH", "PICTURE_HEIGHT"]

#: The table a recording is replayed on (a recording does not say; every packaged scene has this one).
DEFAULT_TABLE = Table(centre=(0.0, 0.0), size=(1.2, 0.8), top=0.75)
#: The pictures' size in pixels.
PICTURE_WIDTH, PICTURE_HEIGHT = 640, 480
PICTURE_FOV = 45.0            # degrees, vertical
PICTURE_AZIMUTH = 250.0       # degrees about z from +x: the eye is off the table's -y side, a little towards -x
PICTURE_ELEVATION = 55.0      # degrees above the table top
WORK_HEIGHT = 0.15            # m above the table top kept in view (a part held up, a hand)
PICTURE_MARGIN = 0.04         # of the image's width and height left free round the work area
PICTURE_LIGHT = (-0.3, -0.5, 1.0)


@functools.lru_cache(maxsize=16)
def picture_camera(table: Table = DEFAULT_TABLE, width: int = PICTURE_WIDTH,
                   height: int = PICTURE_HEIGHT) -> Camera:
    """The camera of every picture of an assembly: the work area, the whole table top, in view.

    The work area is the whole table top: the camera looks at its centre
    from off the table's long ``-y`` edge, a little towards the person's
    end (``-x``), 55 degrees down, and stands as near as it can while the
    table top and the space :data:`WORK_HEIGHT` above it are in the image
    with a margin. The person's end of the table is on the left, the
    robot's (beyond ``+x``) on the right. Wherever on the table an assembly
    ends up, the person's or the robot's, it is in the picture, at the same
    place and scale in both.

    Parameters
    ----------
    table : Table, optional
        The scene's table (:class:`vrdemo.sim.scene.Table`); by default
        :data:`DEFAULT_TABLE`.
    width, height : int, optional
        Image size in pixels.

    Returns
    -------
    Camera
        A :class:`vrdemo.sim.robot.perception.Camera`: its ``view_matrix()``
        and ``projection_matrix()`` are what the pictures are rendered with.
    """
    cx, cy = map(float, table.centre)
    hx, hy = (float(v) / 2 for v in table.size)
    top = float(table.top)
    target = (cx, cy, top)
    a, e = math.radians(PICTURE_AZIMUTH), math.radians(PICTURE_ELEVATION)
    towards_eye = np.array([math.cos(a) * math.cos(e), math.sin(a) * math.cos(e), math.sin(e)])
    corners = np.array([(cx + sx * hx, cy + sy * hy, top + z)
                        for sx in (-1, 1) for sy in (-1, 1) for z in (0.0, WORK_HEIGHT)])

    def camera(distance: float) -> Camera:
        eye = tuple(float(v) for v in np.asarray(target) + distance * towards_eye)
        return Camera(eye, target, fov_deg=PICTURE_FOV, width=width, height=height, near=0.05, far=6.0)

    def fits(distance: float) -> bool:
        cam = camera(distance)
        if (cam.view_matrix() @ np.c_[corners, np.ones(len(corners))].T)[2].max() > -cam.near:
            return False                       # a corner behind the eye
        rc = cam.project(corners)                  # (row, col) of each corner
        shape = np.array([height, width], float)
        return bool(((rc >= PICTURE_MARGIN * shape) & (rc <= (1 - PICTURE_MARGIN) * shape)).all())

    near, far = 0.1, 10.0                      # fits(far) holds, fits(near) does not
    for _ in range(40):                        # bisection to 0.1 mm: the nearest eye that frames the table
        mid = (near + far) / 2
        near, far = (near, mid) if fits(mid) else (mid, far)
    return camera(round(far, 4))


def render_picture(client, camera: Camera) -> np.ndarray:
    """An RGB picture (height x width x 3, uint8) of ``client``'s world through ``camera``
    (TinyRenderer, no display), lit as every picture of an assembly is."""
    rows, cols = camera.shape
    rgba = client.getCameraImage(cols, rows, camera.view_matrix().T.ravel().tolist(),
                                 camera.projection_matrix().T.ravel().tolist(),
                                 renderer=pybullet.ER_TINY_RENDERER,
                                 lightDirection=list(PICTURE_LIGHT), shadow=0)[2]
    return np.asarray(rgba, np.uint8).reshape(rows, cols, 4)[:, :, :3]

COLORS = {"node": [0.85, 0.55, 0.15, 1], "rod": [0.6, 0.65, 0.75, 1], "screw": [0.8, 0.8, 0.3, 1],
          "plate": [0.45, 0.5, 0.55, 1]}


def read_frames(path):
    """Header and frames (z-up) of a recording; minimal reader for rendering only."""
    data = Path(path).read_bytes()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    lines = [ln for ln in data.decode("utf-8").splitlines() if ln.strip()]
    header = json.loads(lines[0])
    frames = []
    for ln in lines[1:]:
        try:
            frames.append(json.loads(ln))
        except json.JSONDecodeError:
            break                                   # a cut-off last line: render what is there
    if header.get("axes") == "unity":
        for o in header["objects"]:
            if "size" in o:
                o["size"] = unity_to_flu(o["size"], extents=True).tolist()
        for f in frames:
            for v in [*f["hands"].values(), *f.get("objects", {}).values()]:
                v["pos"], v["quat"] = unity_to_flu(v["pos"]).tolist(), unity_quat_to_flu(v["quat"]).tolist()
    return header, frames


class _Scene:
    def __init__(self, header, gui=False, table: Table = DEFAULT_TABLE):
        self.c = bullet_client(pybullet.GUI if gui else pybullet.DIRECT)
        c = self.c
        self.table = table
        half = [table.size[0] / 2, table.size[1] / 2, TABLE_THICKNESS / 2]
        c.createMultiBody(0, -1, c.createVisualShape(pybullet.GEOM_BOX, halfExtents=half,
                                                     rgbaColor=[0.55, 0.4, 0.3, 1]),
                          [table.centre[0], table.centre[1], table.top - TABLE_THICKNESS / 2])
        self.body = {}
        for o in header["objects"]:
            size = o.get("size") or [0.03, 0.03, 0.03]
            vis = c.createVisualShape(pybullet.GEOM_BOX, halfExtents=[s / 2 for s in size],
                                      rgbaColor=COLORS.get(o.get("type"), [0.3, 0.6, 0.8, 1]))
            self.body[o["id"]] = c.createMultiBody(0, -1, vis, [0, 0, -5])
        self.hand = {}
        for h in header["hands"]:
            vis = c.createVisualShape(pybullet.GEOM_SPHERE, radius=0.02, rgbaColor=[0.95, 0.8, 0.7, 1])
            self.hand[h] = c.createMultiBody(0, -1, vis, [0, 0, -5])

    def show(self, f):
        c = self.c
        for o, v in f.get("objects", {}).items():
            if o in self.body:
                c.resetBasePositionAndOrientation(self.body[o], v["pos"], v["quat"])
        for h, v in f["hands"].items():
            if h in self.hand:
                c.resetBasePositionAndOrientation(self.hand[h], v["pos"], v["quat"])
                c.changeVisualShape(self.hand[h], -1, rgbaColor=[0.95, 0.3, 0.2, 1] if v.get("grip")
                                    else [0.95, 0.8, 0.7, 1])

    def image(self, width=PICTURE_WIDTH, height=PICTURE_HEIGHT):
        return render_picture(self.c, picture_camera(self.table, width, height))


def replay(path, snapshot=None, video=None, gui: bool = False, every: int = 9, at: float | None = None,
           width: int = PICTURE_WIDTH, height: int = PICTURE_HEIGHT, progress=None,
           table: Table = DEFAULT_TABLE) -> dict:
    """Render a recording: ``snapshot`` PNG of the last frame (or the frame at time ``at``),
    ``video`` animated GIF of every ``every``-th frame, or play it in the GUI.

    The pictures are taken with :func:`picture_camera` of ``table`` (the
    scene's table; a recording does not say which it had), the camera of
    the robot world's pictures. ``progress(done, total)``, when given, is
    called after each frame shown.
    """
    from PIL import Image
    header, frames = read_frames(path)
    if not frames:
        raise ValueError(f"{path}: no frames")
    sc = _Scene(header, gui=gui, table=table)
    out = {"frames": len(frames)}
    try:
        images = []
        shown = None
        t0 = time.perf_counter()
        for i, f in enumerate(frames):
            sc.show(f)
            if video is not None and i % max(1, every) == 0:
                images.append(Image.fromarray(sc.image(width, height)))
            if at is not None and shown is None and f["t"] >= at:
                shown = sc.image(width, height)
            if gui:
                delay = f["t"] - (time.perf_counter() - t0)
                if delay > 0:
                    time.sleep(delay)
            if progress is not None:
                progress(i + 1, len(frames))
        if snapshot is not None:
            img = shown if shown is not None else sc.image(width, height)
            Image.fromarray(img).save(snapshot)
            out["snapshot"] = str(snapshot)
        if video is not None and images:
            dt = frames[-1]["t"] / max(1, len(frames) - 1) * max(1, every)
            images[0].save(video, save_all=True, append_images=images[1:], duration=int(dt * 1000), loop=0)
            out["video"] = str(video)
            out["video_frames"] = len(images)
    finally:
        sc.c.disconnect()
    return out
