"""Cameras: the view and projection matrices every picture is drawn with (window, `render`, figures).

Conventions: world space is y up; matrices are (4, 4) float64 for column vectors (clip = P V x);
the matrix maths is pyrr's (``pyrr.matrix44`` builds row-vector matrices, transposed here).

``framing_camera`` is the headless camera: on the orbit around the centre of the bounding box of
the points, at azimuth / elevation in degrees (azimuth 0, elevation 0 looks along -z), at the
distance where the smallest sphere around that centre holding every point fits the vertical and
horizontal field of view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pyrr import matrix44

FIELD_OF_VIEW = 30.0            # vertical, degrees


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


def view_direction(azimuth: float, elevation: float) -> np.ndarray:
    """Unit vector from the target towards the eye for azimuth / elevation in degrees."""
    az, el = math.radians(azimuth), math.radians(elevation)
    return np.array([math.cos(el) * math.sin(az), math.sin(el), math.cos(el) * math.cos(az)])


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
                   fov_y: float = FIELD_OF_VIEW, margin: float = 1.05) -> Camera:
    """A camera on the orbit around the bounding-box centre of ``points`` that frames all of them."""
    centre, radius = bounding_sphere(points)
    distance = framing_distance(radius, aspect, fov_y, margin)
    eye = centre + distance * view_direction(azimuth, elevation)
    near = max(distance - radius * 1.5, distance * 1e-3)
    return Camera(look_at(eye, centre), perspective(fov_y, aspect, near, distance + radius * 1.5))
