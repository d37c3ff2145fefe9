"""Cameras: the view and projection matrices every picture is drawn with (window, `render`, figures).

Conventions: world space is y up, or z up (``up="z"``, the Options field ``up``: Blender's and
many CAD files'); matrices are (4, 4) float64 for column vectors (clip = P V x); the matrix maths
is pyrr's (``pyrr.matrix44`` builds row-vector matrices, transposed here).  Azimuth / elevation and
the preset views are those of a y-up world; a z-up world is the y-up one turned by +90 degrees
about x (``UP_BASES``): y goes to z, so the front view looks along +y with z up on the screen, as
Blender's numpad 1.

``framing_camera`` is the headless camera: the orbit camera looking from azimuth / elevation in
degrees (azimuth 0, elevation 0 looks along -z, or along +y with z up), placed so that the
projected extent of the points fills ``FRAME_FILL`` of the view's limiting dimension (width or
height), centred: for perspective, the eye is the nearest one from which every point lies inside
the four frustum planes narrowed to that fraction (exact, not a bounding sphere); for
orthographic, the half height is the extent's.  ``sphere_camera`` frames a sphere instead (the
figures' insets).

``OrbitCamera`` is the interactive camera of the window (orbit, pan, zoom towards the cursor,
presets, orthographic toggle) with the same conventions; ``OrbitCamera.framing`` gives the matrices
of ``framing_camera``, so the window's first view is the picture ``render`` makes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pyrr import matrix44, quaternion

FIELD_OF_VIEW = 30.0            # vertical, degrees
FRAME_FILL = 0.9                # framing: the points' projected extent fills this fraction of the view
UP_AXES = ("y", "z")
# the world axes of the y-up frame the orbit is kept in (columns: where its x, y, z go)
UP_BASES = {"y": np.eye(3), "z": np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])}


def up_basis(up: str | None) -> np.ndarray:
    """(3, 3) rotation from the y-up frame to the world of up axis ``up`` (y, z; None: y)."""
    try:
        return UP_BASES[up or "y"]
    except KeyError:
        raise ValueError(f"up axis {up!r} is not one of {', '.join(UP_AXES)}") from None


@dataclass(frozen=True)
class Camera:
    """view (4, 4) world -> view and projection (4, 4) view -> clip, column-vector convention."""

    view: np.ndarray
    projection: np.ndarray

    @property
    def eye(self) -> np.ndarray:
        return np.linalg.inv(self.view)[:3, 3]


def look_at(eye, target, up=(0.0, 1.0, 0.0)) -> np.ndarray:
    """The view matrix of an eye looking at target; straight up or down, the up vector is -z / +z."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    forward = target - eye
    if np.linalg.norm(np.cross(forward, up)) < 1e-9 * max(np.linalg.norm(forward), 1e-300):
        up = np.array([0.0, 0.0, -1.0]) if forward[1] > 0 else np.array([0.0, 0.0, 1.0])
    return np.asarray(matrix44.create_look_at(eye, target, up, dtype=np.float64)).T


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    return np.asarray(matrix44.create_perspective_projection(fov_y_degrees, aspect, near, far,
                                                             dtype=np.float64)).T


def orthographic(half_height: float, aspect: float, near: float, far: float) -> np.ndarray:
    """An orthographic projection showing [-half_height * aspect, ..] x [-half_height, half_height]."""
    hw = half_height * aspect
    return np.asarray(matrix44.create_orthogonal_projection(-hw, hw, -half_height, half_height, near, far,
                                                            dtype=np.float64)).T


def view_direction(azimuth: float, elevation: float, up: str | None = "y") -> np.ndarray:
    """Unit vector from the target towards the eye for azimuth / elevation in degrees (world of up axis ``up``)."""
    az, el = math.radians(azimuth), math.radians(elevation)
    return up_basis(up) @ np.array([math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)])


def bounding_sphere(points: np.ndarray) -> tuple[np.ndarray, float]:
    """(centre of the bounding box, radius of the smallest sphere around it holding every point)."""
    points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if points.size == 0:
        points = np.zeros((1, 3))
    lo, hi = points.min(0), points.max(0)
    centre = (lo + hi) / 2
    radius = float(np.sqrt(((points - centre) ** 2).sum(1).max())) or 1.0
    return centre, radius


def framing_distance(radius: float, aspect: float, fov_y: float = FIELD_OF_VIEW, margin: float = 1.05) -> float:
    """How far from the centre a perspective camera must be for the sphere to fit both fields of view."""
    half = math.radians(fov_y) / 2
    half = min(half, math.atan(math.tan(half) * aspect))
    return radius * margin / math.sin(half)


def framing_camera(points: np.ndarray, azimuth: float, elevation: float, aspect: float,
                   fov_y: float = FIELD_OF_VIEW, fill: float = FRAME_FILL, up: str | None = "y",
                   orthographic: bool = False) -> Camera:
    """A camera looking from azimuth / elevation that frames ``points``: their projected extent fills
    ``fill`` of the view's width or height (whichever limits), centred (OrbitCamera.frame)."""
    return OrbitCamera.framing(points, azimuth, elevation, aspect, fov_y, fill, up, orthographic).camera(aspect)


def sphere_camera(centre, radius: float, azimuth: float, elevation: float, aspect: float,
                  fov_y: float = FIELD_OF_VIEW, margin: float = 1.05, up: str | None = "y") -> Camera:
    """A perspective camera on the orbit around ``centre`` whose view holds the sphere of ``radius``
    (``margin`` times it) in both fields of view: a region of a model (the figures' insets)."""
    cam = OrbitCamera(target=np.asarray(centre, np.float64).copy(), fov_y=fov_y, radius=float(radius), up=up or "y")
    cam.set_view(azimuth, elevation)
    cam.distance = framing_distance(float(radius), aspect, fov_y, margin)
    return cam.camera(aspect)


# --------------------------------------------------------------------------- the interactive camera

ORBIT_RADIANS_PER_UNIT = math.pi        # a drag across the view's height turns the model half a turn
ZOOM_LIMITS = (1e-3, 1e3)               # distance, in multiples of the framed radius

# Preset views (as Blender's numpad 1 / 3 / 7 and their Ctrl variants): (azimuth, elevation).
# Front looks along -z, side (right) along -x, top down the -y axis with -z up on the screen (in the
# y-up frame; with z up: front along +y, right along -x, top down the -z axis with +y up).
PRESET_VIEWS = {
    "front": (0.0, 0.0), "back": (180.0, 0.0),
    "right": (90.0, 0.0), "left": (-90.0, 0.0),
    "top": (0.0, 90.0), "bottom": (0.0, -90.0),
}
HOME_VIEW = (30.0, 20.0)                # the view of `semisharp render` (its --view default)


def _centred(coord: np.ndarray, depth: np.ndarray) -> float:
    """The eye coordinate e along one screen axis that centres the projections (c - e) / depth of
    points at coordinates ``coord`` and depths ``depth`` (> 0): max + min = 0, by bisection (the
    sum falls monotonically with e)."""
    lo, hi = float(coord.min()), float(coord.max())
    for _ in range(200):
        mid = (lo + hi) / 2
        s = (coord - mid) / depth
        if s.max() + s.min() > 0:
            lo = mid
        else:
            hi = mid
        if hi - lo <= 1e-15 * max(abs(lo), abs(hi), 1e-300):
            break
    return (lo + hi) / 2


def _rotation_from_view(azimuth: float, elevation: float) -> np.ndarray:
    """The camera orientation (pyrr quaternion, x y z w) of an orbit at azimuth / elevation in degrees.

    The camera looks along its -z axis, from view_direction(azimuth, elevation); its up vector is
    the orbit's (world y tilted by the elevation), so at elevation 90 (top) it is -z turned by the
    azimuth: the model's front at the bottom of the screen, as in Blender's top view.
    """
    yaw = quaternion.create_from_y_rotation(math.radians(azimuth))
    pitch = quaternion.create_from_x_rotation(-math.radians(elevation))
    return quaternion.normalize(quaternion.cross(yaw, pitch))


@dataclass
class OrbitCamera:
    """The window's camera: an orbit around ``target`` that never flips.

    State: ``target`` (3,), ``distance`` from the target to the eye, ``rotation`` a unit quaternion
    (pyrr's x, y, z, w) turning camera axes into the axes of the y-up frame (the camera looks along
    its -z), the vertical field of view, perspective or orthographic projection, ``radius``, the
    size of what was framed (near and far planes, zoom limits), and ``up``, the world's up axis (y
    or z: the y-up frame is turned into the world by ``up_basis``, so presets, azimuth / elevation
    and orbiting follow it).  Orbiting turns the camera about the world's up
    axis (horizontal drags) and about its own right axis (vertical drags), composed as quaternions:
    going over a pole keeps turning smoothly (the picture goes upside down, nothing jumps), unlike
    an azimuth / elevation pair that flips at +-90 degrees.

    All interaction is in view units: ``dx``, ``dy`` are fractions of the view's height (a pixel
    delta divided by the height in pixels), cursor positions are normalised device coordinates
    (-1..1, y up).  ``camera(aspect)`` gives the matrices; ``home`` is what ``reset`` returns to.
    """

    target: np.ndarray = field(default_factory=lambda: np.zeros(3))
    distance: float = 5.0
    rotation: np.ndarray = field(default_factory=lambda: _rotation_from_view(*HOME_VIEW))
    fov_y: float = FIELD_OF_VIEW
    orthographic: bool = False
    radius: float = 1.0
    home: "OrbitCamera | None" = field(default=None, repr=False, compare=False)
    up: str = "y"

    # ------------------------------------------------------------------ basis and matrices

    def _frame_axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) in the y-up frame the orbit is kept in."""
        q = self.rotation
        return tuple(np.asarray(quaternion.apply_to_vector(q, np.array(a, np.float64)))
                     for a in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0)))

    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(right, up, back) unit vectors in world space; the eye is at target + distance * back."""
        basis = up_basis(self.up)
        return tuple(basis @ a for a in self._frame_axes())

    @property
    def eye(self) -> np.ndarray:
        return self.target + self.distance * self.axes()[2]

    def half_height(self) -> float:
        """Half the visible height at the target's distance (the orthographic view's half height)."""
        return self.distance * math.tan(math.radians(self.fov_y) / 2)

    def camera(self, aspect: float) -> Camera:
        """The view and projection matrices for a view of width / height ``aspect``."""
        right, up, back = self.axes()
        eye = self.target + self.distance * back
        view = np.eye(4)
        view[0, :3], view[1, :3], view[2, :3] = right, up, back
        view[:3, 3] = -view[:3, :3] @ eye
        depth = self.radius * 1.5
        if self.orthographic:
            proj = orthographic(self.half_height(), aspect, self.distance - depth, self.distance + depth)
        else:
            near = max(self.distance - depth, self.distance * 1e-3)
            proj = perspective(self.fov_y, aspect, near, self.distance + depth)
        return Camera(view, proj)

    def project(self, point, aspect: float) -> np.ndarray:
        """Normalised device coordinates (x, y, z) of a world point."""
        cam = self.camera(aspect)
        clip = cam.projection @ cam.view @ np.append(np.asarray(point, np.float64), 1.0)
        return clip[:3] / clip[3]

    def ray(self, ndc, aspect: float) -> tuple[np.ndarray, np.ndarray]:
        """(origin, unit direction) of the world-space ray through a cursor at ``ndc`` (x, y)."""
        right, up, back = self.axes()
        h = self.half_height()
        offset = right * (ndc[0] * h * aspect) + up * (ndc[1] * h)
        if self.orthographic:
            return self.eye + offset, -back
        d = self.target + offset - self.eye
        return self.eye, d / np.linalg.norm(d)

    # ------------------------------------------------------------------ interaction

    def orbit(self, dx: float, dy: float) -> None:
        """Turn about the world's up axis by dx and about the camera's right axis by dy (view heights).

        Dragging right turns the model to the right, dragging down shows more of its top.  Upside
        down (past a pole) the horizontal turn is mirrored so that the model still follows the hand.
        """
        up_world = self._frame_axes()[1][1] >= 0.0     # the camera's up along the world's
        yaw = -dx * ORBIT_RADIANS_PER_UNIT * (1.0 if up_world else -1.0)
        pitch = -dy * ORBIT_RADIANS_PER_UNIT
        q = quaternion.cross(quaternion.create_from_y_rotation(yaw), self.rotation)
        q = quaternion.cross(q, quaternion.create_from_x_rotation(pitch))
        self.rotation = quaternion.normalize(q)

    def pan(self, dx: float, dy: float) -> None:
        """Move the target with the cursor: a point at the target's depth stays under the cursor."""
        right, up, _ = self.axes()
        scale = 2.0 * self.half_height()
        self.target = self.target - right * (dx * scale) + up * (dy * scale)

    def zoom(self, factor: float, towards=(0.0, 0.0), aspect: float = 1.0) -> None:
        """Scale the distance by ``factor`` (< 1 moves closer), keeping the point at the target's
        depth under the cursor ``towards`` (ndc) where it is (perspective and orthographic alike)."""
        lo, hi = (self.radius * z for z in ZOOM_LIMITS)
        new_distance = min(max(self.distance * factor, lo), hi)
        factor = new_distance / self.distance
        right, up, _ = self.axes()
        h = self.half_height()
        under_cursor = right * (towards[0] * h * aspect) + up * (towards[1] * h)
        self.target = self.target + (1.0 - factor) * under_cursor
        self.distance = new_distance

    def set_view(self, azimuth: float, elevation: float) -> None:
        """Look from azimuth / elevation in degrees (as framing_camera), keeping target and distance."""
        self.rotation = _rotation_from_view(azimuth, elevation)

    def preset(self, name: str) -> None:
        """One of PRESET_VIEWS: front, back, right, left, top, bottom."""
        self.set_view(*PRESET_VIEWS[name])

    def toggle_orthographic(self) -> None:
        """Perspective <-> orthographic; what is at the target's depth keeps its size on screen."""
        self.orthographic = not self.orthographic

    def frame(self, points, aspect: float, fill: float = FRAME_FILL) -> None:
        """Frame ``points`` from the current direction: their projected extent fills ``fill`` of the
        view's width or height (whichever limits) and is centred in the view.

        Perspective: in the camera's axes (right r, up u, back b) a point p is inside the frustum
        narrowed to ``fill`` when |p.r - e.r| <= t_x (e.b - p.b) (t_x = fill tan of half the
        horizontal field of view), and as much for u.  The two planes of one axis give the eye's
        least depth e.b = (A + B) / (2 t_x) with A = max(p.r + t_x p.b), B = max(-p.r + t_x p.b),
        and the centred e.r = (A - B) / 2; the deeper of the two axes' depths wins, and the other
        axis is centred on the screen at that depth (``_centred``).  Orthographic: the half height is that of the extent.
        The target is the point on the view axis at the depth of the bounding-box centre (the
        orbit turns about the model), ``radius`` the bounding sphere's (near / far, zoom limits).
        """
        pts = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if pts.size == 0:
            pts = np.zeros((1, 3))
        centre, radius = bounding_sphere(pts)
        right, up, back = self.axes()
        x, y, z = pts @ right, pts @ up, pts @ back
        depth_c = float(centre @ back)
        th = math.tan(math.radians(self.fov_y) / 2)
        if self.orthographic:
            ex, ey = (x.max() + x.min()) / 2, (y.max() + y.min()) / 2
            half = max((y.max() - y.min()) / 2, (x.max() - x.min()) / (2 * aspect)) / fill
            if not half > 0:                       # one point (or all on the view axis)
                half = radius
            distance = half / th
        else:
            solutions = []
            for coord, t in ((x, th * aspect * fill), (y, th * fill)):
                a, b = float((coord + t * z).max()), float((-coord + t * z).max())
                solutions.append(((a + b) / (2 * t), (a - b) / 2))
            eye_depth = max(solutions[0][0], solutions[1][0], float(z.max()) + 0.05 * radius)
            ex, ey = solutions[0][1], solutions[1][1]
            # the other axis (and both, where the floor on the depth won): centred on the screen
            if eye_depth > solutions[0][0]:
                ex = _centred(x, eye_depth - z)
            if eye_depth > solutions[1][0]:
                ey = _centred(y, eye_depth - z)
            distance = eye_depth - depth_c
        self.target = ex * right + ey * up + depth_c * back
        self.radius = radius
        self.distance = float(distance)

    def remember_home(self) -> None:
        """Make the current view the one ``reset`` returns to."""
        self.home = self.copy()

    def reset(self) -> None:
        """Back to the remembered home view (the view after the model was framed on loading); the
        projection (perspective or orthographic) stays the one the user chose."""
        if self.home is not None:
            h = self.home
            self.target, self.distance, self.rotation = h.target.copy(), h.distance, h.rotation.copy()
            self.radius = h.radius

    def copy(self) -> "OrbitCamera":
        return OrbitCamera(self.target.copy(), self.distance, self.rotation.copy(), self.fov_y,
                           self.orthographic, self.radius, self.home, self.up)

    @classmethod
    def framing(cls, points, azimuth: float, elevation: float, aspect: float,
                fov_y: float = FIELD_OF_VIEW, fill: float = FRAME_FILL, up: str | None = "y",
                orthographic: bool = False) -> "OrbitCamera":
        """The orbit camera of framing_camera(points, azimuth, elevation, aspect, ...): the same matrices."""
        up_basis(up)                               # refuses an unknown axis
        cam = cls(fov_y=fov_y, orthographic=bool(orthographic), up=up or "y")
        cam.set_view(azimuth, elevation)
        cam.frame(points, aspect, fill)
        return cam
