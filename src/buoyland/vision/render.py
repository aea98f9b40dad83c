"""A synthetic downward camera: what the camera sees for a vehicle pose above the deck.

Every pixel's ray (pinhole model, camera-to-body rotation of :mod:`.pipeline`, body attitude)
is intersected with the deck plane; the hit point is coloured by the target (a red disc and an
optional ring, :class:`~buoyland.vision.detector.TargetDesign`), the grey deck within its
radius, or the sea beyond, with a wave texture. On top: lighting gain, sensor noise, Gaussian
blur, sun glint (bright specular spots on the sea) and other red objects on the deck. The truth
of every frame is known: the target centre relative to the camera in body axes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

from ..core.frames import t_nb
from .detector import TargetDesign
from .pipeline import BODY_FROM_CAMERA, CASPA_VL, PinholeCamera

__all__ = ["Scene", "render", "true_relative_position"]


@dataclass(frozen=True)
class Scene:
    """What is in view and how it looks.

    Parameters
    ----------
    target : TargetDesign
        The target on the deck centre.
    deck_radius : float
        Deck radius (m).
    deck : (r, g, b)
        The deck's colour.
    light : float
        Lighting gain (1 = nominal).
    noise : float
        Sensor noise standard deviation (grey levels).
    blur : float
        Gaussian blur sigma (pixels); 0 for none.
    glints : int
        Number of sun-glint spots on the sea.
    distractor : tuple of float
        A red square on the deck: (north, east, side) in m; side 0 for none.
    squares : tuple of (north, east, side, turn)
        More red squares (m, m, m, deg).
    discs : tuple of (north, east, diameter)
        Other red discs (m).
    bars : tuple of (north, east, length, width, turn)
        Red rectangles, for example a bar or a strap (m, deg).
    glare : float
        Veiling glare: a bright haze over part of the frame, the fraction of white at its
        centre (0 for none), at a place drawn from ``seed``.
    painted : tuple of (north, east, diameter, (r, g, b))
        Discs of any colour on the deck or the sea (m, RGB): orange, pink, brown look-alikes.
    motion : (length, angle)
        Motion blur: a straight smear of ``length`` pixels at ``angle`` deg from the image's
        x axis (0 for none), applied before the noise as a moving camera's exposure does.
    chop : float
        Short-crested chop on the sea: the standard deviation (grey levels) of a random
        texture 2-6 px in scale, drawn from ``seed`` (0 for the smooth swell alone).
    seed : int
        Seed of the noise, texture and glint positions.
    """

    target: TargetDesign = TargetDesign()
    deck_radius: float = 1.5
    deck: tuple[int, int, int] = (150, 150, 145)
    light: float = 1.0
    noise: float = 3.0
    blur: float = 0.7
    glints: int = 0
    distractor: tuple[float, float, float] = (0.0, 0.0, 0.0)
    squares: tuple[tuple[float, float, float, float], ...] = ()
    discs: tuple[tuple[float, float, float], ...] = ()
    bars: tuple[tuple[float, float, float, float, float], ...] = ()
    glare: float = 0.0
    painted: tuple[tuple[float, float, float, tuple[int, int, int]], ...] = ()
    motion: tuple[float, float] = (0.0, 0.0)
    chop: float = 0.0
    seed: int = 0


def true_relative_position(
    north: float, east: float, height: float, attitude: tuple[float, float, float]
) -> np.ndarray:
    """The target centre (at the origin of the deck plane) relative to a camera at
    (north, east) and ``height`` above the deck, in body axes (m)."""
    r_ned = np.array([-north, -east, height])
    return t_nb(*attitude) @ r_ned


def render(
    north: float,
    east: float,
    height: float,
    attitude: tuple[float, float, float] = (0.0, 0.0, 0.0),
    scene: Scene = Scene(),
    camera: PinholeCamera = CASPA_VL,
) -> np.ndarray:
    """An RGB uint8 frame of the downward camera at (north, east) and ``height`` (m) above the
    deck centre, with Euler angles ``attitude`` (rad).

    Parameters
    ----------
    north, east, height : float
        Camera position relative to the target (m).
    attitude : tuple of float
        Roll, pitch, yaw (rad).
    scene : Scene
        Target, deck, lighting and disturbances.
    camera : PinholeCamera
        The camera model.
    """
    rng = np.random.default_rng(scene.seed)
    u, v = np.meshgrid(np.arange(camera.width, dtype=float), np.arange(camera.height, dtype=float))
    d_cam = np.stack(
        [(u - camera.cx) / camera.fx, (v - camera.cy) / camera.fy, np.ones_like(u)], axis=-1
    )
    r_nb = t_nb(*attitude).T @ BODY_FROM_CAMERA
    d_ned = d_cam @ r_nb.T
    dz = d_ned[..., 2]
    hits = dz > 1e-6
    s = np.where(hits, height / np.where(hits, dz, 1.0), np.inf)
    pn = north + s * d_ned[..., 0]
    pe = east + s * d_ned[..., 1]
    r = np.hypot(pn, pe)
    img = np.empty((camera.height, camera.width, 3))
    # sea with a wave texture, deck, target
    wave = 0.5 + 0.5 * np.sin(0.9 * pn + 0.4 * pe) * np.cos(0.5 * pn - 1.1 * pe)
    img[...] = np.stack([20 + 15 * wave, 60 + 30 * wave, 110 + 40 * wave], axis=-1)
    if scene.chop > 0:
        small = rng.normal(0.0, 1.0, (camera.height // 4 + 1, camera.width // 4 + 1))
        tex = cv2.resize(small, (camera.width, camera.height), interpolation=cv2.INTER_CUBIC)
        img += scene.chop * tex[..., None] * np.array([0.6, 0.9, 1.0])
    deck = hits & (r <= scene.deck_radius)
    img[deck] = scene.deck
    t = scene.target
    red = hits & (r <= t.disc / 2)
    if t.ring_outer > 0:
        red |= hits & (r >= t.ring_inner / 2) & (r <= t.ring_outer / 2)
    rects = [(dn, de, side, side, 0.0) for dn, de, side in (scene.distractor,) if side > 0]
    rects += [(dn, de, side, side, turn) for dn, de, side, turn in scene.squares]
    rects += list(scene.bars)
    for dn, de, length, width, turn in rects:
        c, s_ = math.cos(math.radians(turn)), math.sin(math.radians(turn))
        along = c * (pn - dn) + s_ * (pe - de)
        across = -s_ * (pn - dn) + c * (pe - de)
        red |= hits & (np.abs(along) <= length / 2) & (np.abs(across) <= width / 2)
    for dn, de, diameter in scene.discs:
        red |= hits & (np.hypot(pn - dn, pe - de) <= diameter / 2)
    img[red] = (205, 25, 30)
    for dn, de, diameter, colour in scene.painted:
        img[hits & (np.hypot(pn - dn, pe - de) <= diameter / 2)] = colour
    img *= scene.light
    for _ in range(scene.glints):  # specular spots on the sea, in image space
        cx, cy = rng.uniform(0, camera.width), rng.uniform(0, camera.height)
        ax = rng.uniform(3, 12)
        mask = np.zeros((camera.height, camera.width), np.uint8)
        cv2.ellipse(
            mask, (int(cx), int(cy)), (int(ax), int(ax * 0.6)), rng.uniform(0, 180), 0, 360, 1, -1
        )
        sea = mask.astype(bool) & ~deck
        img[sea] = (255, 250, 240)
    if scene.glare > 0:  # a veiling haze toward white, Gaussian in image space
        gx, gy = rng.uniform(0.2, 0.8) * camera.width, rng.uniform(0.2, 0.8) * camera.height
        sigma = 0.3 * camera.width
        g = scene.glare * np.exp(-((u - gx) ** 2 + (v - gy) ** 2) / (2 * sigma**2))
        img = img * (1 - g[..., None]) + 255.0 * g[..., None]
    if scene.blur > 0:
        img = cv2.GaussianBlur(img, (0, 0), scene.blur)
    length, angle = scene.motion
    if length > 1:
        k = int(math.ceil(length)) | 1
        kernel = np.zeros((k, k), np.float32)
        c_, s2 = math.cos(math.radians(angle)), math.sin(math.radians(angle))
        for a in np.linspace(-0.5 * length, 0.5 * length, 4 * k):
            kernel[int(round(k // 2 + a * s2)), int(round(k // 2 + a * c_))] += 1.0
        img = cv2.filter2D(img, -1, kernel / kernel.sum(), borderType=cv2.BORDER_REFLECT)
    if scene.noise > 0:
        img = img + rng.normal(0, scene.noise, img.shape)
    return np.clip(img, 0, 255).astype(np.uint8)
