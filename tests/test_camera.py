"""viewer/gpu/camera.py: the headless framing camera and the window's orbit camera (no GL needed)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from viewer.gpu.camera import (PRESET_VIEWS, OrbitCamera, framing_camera, view_direction)

POINTS = np.random.default_rng(7).normal(size=(200, 3)) * [2.0, 1.0, 0.5] + [3.0, -1.0, 2.0]


def ndc(cam: OrbitCamera, point, aspect):
    return cam.project(point, aspect)[:2]


@pytest.mark.parametrize("azimuth, elevation, aspect", [(30, 20, 1.5), (-120, -45, 0.6), (200, 89.5, 1.0)])
def test_orbit_camera_framing_gives_the_headless_cameras_matrices(azimuth, elevation, aspect):
    a = framing_camera(POINTS, azimuth, elevation, aspect)
    b = OrbitCamera.framing(POINTS, azimuth, elevation, aspect).camera(aspect)
    np.testing.assert_allclose(b.view, a.view, atol=1e-12)
    np.testing.assert_allclose(b.projection, a.projection, atol=1e-12)


@pytest.mark.parametrize("aspect", [0.5, 1.0, 2.5])
@pytest.mark.parametrize("view", [(0, 0), (30, 20), (135, -60), (10, 90)])
def test_frame_all_contains_every_point_and_fills_the_view(aspect, view):
    for orthographic in (False, True):
        cam = OrbitCamera()
        cam.set_view(*view)
        cam.orthographic = orthographic
        cam.frame(POINTS, aspect)
        p = np.array([cam.project(x, aspect) for x in POINTS])
        assert np.all(np.abs(p[:, :2]) <= 1.0), "a framed point lies outside the view"
        assert np.all(np.abs(p[:, 2]) <= 1.0), "a framed point is clipped by the near or far plane"
        assert np.abs(p[:, :2]).max() > 0.3, "framing leaves the view mostly empty"


def test_orbit_over_the_pole_turns_smoothly_without_a_flip():
    cam = OrbitCamera(distance=4.0)
    cam.set_view(0.0, 70.0)
    step = 0.005                              # view heights per event: pi * 0.005 rad = 0.9 degrees
    eyes, ups = [cam.eye], [cam.axes()[1]]
    for _ in range(45):                       # 40.5 degrees further down: 20 degrees past the top
        cam.orbit(0.0, step)
        eyes.append(cam.eye)
        ups.append(cam.axes()[1])
    eyes, ups = np.array(eyes), np.array(ups)
    angle = math.pi * step
    # every step moves the eye by one small arc and turns the up vector by the same small angle
    moves = np.linalg.norm(np.diff(eyes, axis=0), axis=1)
    np.testing.assert_allclose(moves, 2 * 4.0 * math.sin(angle / 2), rtol=1e-9)
    turns = np.einsum("ij,ij->i", ups[1:], ups[:-1])
    np.testing.assert_allclose(turns, math.cos(angle), rtol=1e-9)
    # it went over the top (highest eye in the middle) and came down on the far side, upside down
    assert eyes[:, 1].argmax() not in (0, len(eyes) - 1)
    assert eyes[-1][2] < 0 < eyes[0][2]
    assert ups[-1][1] < 0
    assert abs(np.linalg.norm(cam.rotation) - 1) < 1e-12


def test_orbit_follows_the_hand_and_undoes_itself():
    cam = OrbitCamera()
    cam.set_view(0.0, 0.0)
    start = cam.rotation.copy()
    cam.orbit(0.1, 0.0)                       # drag right: the camera moves to the model's left
    assert cam.eye[0] < 0
    cam.orbit(-0.1, 0.0)
    np.testing.assert_allclose(np.abs(cam.rotation @ start), 1.0, atol=1e-12)
    cam.orbit(0.0, 0.1)                       # drag down: more of the top is seen
    assert cam.eye[1] > 0
    cam.orbit(2.0, 0.0)                       # two view heights: a full turn about the up axis
    cam.orbit(0.0, -0.1)
    np.testing.assert_allclose(np.abs(cam.rotation @ start), 1.0, atol=1e-9)
    # the surface facing the camera moves right when dragged right, the right way up and past a
    # pole (upside down, the horizontal turn is mirrored so that the model still follows the hand)
    for pitch in (0.0, 0.75):                 # 0 and 135 degrees: looking from the front, from behind upside down
        cam.set_view(0.0, 0.0)
        cam.orbit(0.0, pitch)
        assert (cam.axes()[1][1] < 0) == (pitch > 0.5)
        near_side = cam.target + 0.5 * cam.axes()[2]
        assert ndc(cam, near_side, 1.0)[0] == pytest.approx(0.0, abs=1e-12)
        cam.orbit(0.01, 0.0)
        assert ndc(cam, near_side, 1.0)[0] > 0.005


@pytest.mark.parametrize("orthographic", [False, True])
@pytest.mark.parametrize("cursor", [(0.5, -0.3), (-0.9, 0.8), (0.0, 0.0)])
def test_zoom_keeps_the_point_under_the_cursor(orthographic, cursor):
    aspect = 1.6
    cam = OrbitCamera.framing(POINTS, 40, 25, aspect)
    cam.orthographic = orthographic
    right, up, _ = cam.axes()
    h = cam.half_height()
    under = cam.target + right * cursor[0] * h * aspect + up * cursor[1] * h
    np.testing.assert_allclose(ndc(cam, under, aspect), cursor, atol=1e-12)
    for factor in (0.5, 0.8, 1.7):
        distance = cam.distance
        cam.zoom(factor, cursor, aspect)
        assert cam.distance == pytest.approx(distance * factor)
        np.testing.assert_allclose(ndc(cam, under, aspect), cursor, atol=1e-9)


def test_zoom_stops_at_its_limits():
    cam = OrbitCamera.framing(POINTS, 0, 0, 1.0)
    for _ in range(200):
        cam.zoom(0.5)
    assert cam.distance == pytest.approx(cam.radius * 1e-3)
    for _ in range(200):
        cam.zoom(2.0)
    assert cam.distance == pytest.approx(cam.radius * 1e3)


@pytest.mark.parametrize("orthographic", [False, True])
def test_pan_moves_the_target_depth_with_the_cursor(orthographic):
    aspect = 1.25
    cam = OrbitCamera.framing(POINTS, -30, 10, aspect)
    cam.orthographic = orthographic
    right, up, _ = cam.axes()
    point = cam.target + right * 0.3 - up * 0.2
    before = ndc(cam, point, aspect)
    dx, dy = 0.1, -0.05                     # fractions of the view height, screen y down
    cam.pan(dx, dy)
    np.testing.assert_allclose(ndc(cam, point, aspect) - before, [2 * dx / aspect, -2 * dy], atol=1e-12)


@pytest.mark.parametrize("name, eye_axis, up_axis", [
    ("front", [0, 0, 1], [0, 1, 0]), ("back", [0, 0, -1], [0, 1, 0]),
    ("right", [1, 0, 0], [0, 1, 0]), ("left", [-1, 0, 0], [0, 1, 0]),
    ("top", [0, 1, 0], [0, 0, -1]), ("bottom", [0, -1, 0], [0, 0, 1])])
def test_presets_look_along_the_axes_like_blenders_numpad(name, eye_axis, up_axis):
    cam = OrbitCamera(target=np.array([1.0, 2.0, 3.0]), distance=3.0)
    cam.orbit(0.3, 0.2)
    cam.preset(name)
    np.testing.assert_allclose(cam.eye, cam.target + 3.0 * np.array(eye_axis), atol=1e-12)
    np.testing.assert_allclose(cam.axes()[1], up_axis, atol=1e-12)
    np.testing.assert_allclose(cam.axes()[2], view_direction(*PRESET_VIEWS[name]), atol=1e-12)


def test_orthographic_toggle_keeps_the_size_at_the_target_and_reset_returns_home():
    """Reset returns to the remembered view and keeps the projection the user chose."""
    aspect = 1.5
    cam = OrbitCamera.framing(POINTS, 30, 20, aspect)
    cam.remember_home()
    right, up, _ = cam.axes()
    point = cam.target + right * 0.7 + up * 0.4
    before = ndc(cam, point, aspect)
    cam.toggle_orthographic()
    assert cam.orthographic
    np.testing.assert_allclose(ndc(cam, point, aspect), before, atol=1e-12)
    home = cam.camera(aspect)
    cam.toggle_orthographic()
    cam.toggle_orthographic()
    cam.orbit(0.3, -0.2)
    cam.pan(0.1, 0.1)
    cam.zoom(0.3, (0.2, 0.2), aspect)
    cam.reset()
    np.testing.assert_allclose(cam.camera(aspect).view, home.view, atol=1e-12)
    np.testing.assert_allclose(cam.camera(aspect).projection, home.projection, atol=1e-12)


def test_the_ray_through_the_cursor_projects_back_to_it():
    aspect = 1.3
    for orthographic in (False, True):
        cam = OrbitCamera.framing(POINTS, 75, -15, aspect)
        cam.orthographic = orthographic
        origin, direction = cam.ray((0.4, -0.6), aspect)
        assert np.linalg.norm(direction) == pytest.approx(1.0)
        np.testing.assert_allclose(ndc(cam, origin + direction * cam.distance * 0.9, aspect), (0.4, -0.6), atol=1e-9)
