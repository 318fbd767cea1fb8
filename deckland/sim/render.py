"""Renderer of the planar world: ground or sea, the platform's hull and deck, the sky.

Every textured surface is a plane, and a plane maps onto the image by a homography, so
each layer is one ``cv2.warpPerspective`` of a mip-map level: exact projective geometry
for any tilt of camera and deck, at the cost of a few small image warps per frame.

Anti-aliasing: each plane is sampled from the mip level whose texel matches the
footprint of a (supersampled) pixel, blending two levels (trilinear filtering; per
pixel where the footprint varies across the image, as towards a horizon); the frame is
rendered ``supersample`` times larger and area-averaged down, which also smooths the
edges of the deck and hull.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
from numba import njit

from deckland.sim.camera import CameraConfig
from deckland.sim.markers import DeckTexture
from deckland.sim.platforms import Box
from deckland.sim.textures import Texture

NEAR = 0.05
SKY_HORIZON_BGR = np.array([225.0, 215.0, 200.0])
SKY_ZENITH_BGR = np.array([200.0, 150.0, 100.0])
HAZE_DISTANCE = 400.0
# Water layers drift over time (m/s) and the second is turned, so waves appear to move.
WATER_DRIFT = ((0.25, 0.1), (-0.15, 0.2))
WATER_TURN = 0.6


@dataclass(frozen=True)
class ImageEffects:
    """Photometric changes applied to the rendered frame (domain randomisation)."""

    brightness: float = 0.0
    """Added to intensities in [0, 1] units."""
    contrast: float = 1.0
    """Gain about mid-grey."""
    gamma: float = 1.0
    """Output = input ** gamma (after brightness and contrast)."""
    noise_std: float = 0.0
    """Standard deviation of additive Gaussian sensor noise, in grey levels."""
    blur_sigma: float = 0.0
    """Gaussian blur (defocus/motion) in output pixels."""
    pad_gain: float = 1.0
    """The deck plate's grey levels, pad included, times this (shade, dust, exposure)."""
    pad_offset: float = 0.0
    """…plus this, in grey levels (applied where the plate covers the pixel)."""
    pad_shadow: float = 0.0
    """The share of light a shadow cast across part of the plate takes away (0: none)."""
    pad_shadow_angle: float = 0.0
    """rad, deck frame: the direction, from the plate's centre, in which the shadow lies."""
    pad_shadow_edge: float = 0.0
    """m: how far from the plate's centre the shadow's edge runs, along that direction."""
    pad_wear: float = 0.0
    """Dust and scuffs on the plate, 0-1 (``DeckTexture.look``)."""
    pad_wear_seed: int = 0
    """Where the dust and scuffs lie."""

    def __post_init__(self) -> None:
        for name in (
            "brightness",
            "contrast",
            "gamma",
            "noise_std",
            "blur_sigma",
            "pad_gain",
            "pad_offset",
            "pad_shadow",
            "pad_shadow_angle",
            "pad_shadow_edge",
            "pad_wear",
        ):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"ImageEffects.{name} must be finite, got {value}")
        if (
            self.contrast < 0
            or self.gamma <= 0
            or self.noise_std < 0
            or self.blur_sigma < 0
            or self.pad_gain < 0
            or not 0 <= self.pad_shadow < 1
            or not 0 <= self.pad_wear <= 1
        ):
            raise ValueError(f"ImageEffects out of range: {self}")

    @property
    def identity(self) -> bool:
        return self == ImageEffects()

    @staticmethod
    def random(rng: np.random.Generator) -> ImageEffects:
        """A draw from the randomisation ranges used for training and robustness tests."""
        return ImageEffects(
            brightness=float(rng.uniform(-0.15, 0.15)),
            contrast=float(rng.uniform(0.7, 1.3)),
            gamma=float(rng.uniform(0.7, 1.4)),
            noise_std=float(rng.uniform(0.0, 6.0)),
            blur_sigma=float(rng.choice([0.0, 0.0, rng.uniform(0.3, 1.0)])),
        )

    @staticmethod
    def random_pad_shading(rng: np.random.Generator) -> dict[str, float | int]:
        """A draw of the deck's own look, for training only. Its gain and offset spread the
        pad's mean grey over the grounds' (~65–250), so that its brightness against the
        ground is no cue and a net must learn its ring-and-cross pattern. Why: the land
        detection net failed where the pad's mean matches the ground's, though a matched
        filter finds the pattern there. A shadow across part of it and dust and scuffs
        lower the pattern's contrast where they lie, as on a real deck."""
        look = {"pad_gain": float(rng.uniform(0.35, 1.0)), "pad_offset": float(rng.uniform(0, 90))}
        # Half the plates lie partly in a shadow (of a mast, a crane, the drone's own),
        # and each is worn and dusty to its own degree.
        if rng.random() < 0.5:
            look["pad_shadow"] = float(rng.uniform(0.3, 0.7))
            look["pad_shadow_angle"] = float(rng.uniform(-math.pi, math.pi))
            look["pad_shadow_edge"] = float(rng.uniform(-0.6, 0.6))
        look["pad_wear"] = float(rng.uniform(0.0, 0.8))
        look["pad_wear_seed"] = int(rng.integers(2**31))
        return look

    @property
    def shades_pad(self) -> bool:
        return (self.pad_gain, self.pad_offset) != (1.0, 0.0)

    @property
    def marks_pad(self) -> bool:
        """Whether the plate itself looks different: a shadow on it, dust or wear."""
        return self.pad_shadow > 0 or self.pad_wear > 0

    def deck_look(self, texture: DeckTexture) -> DeckTexture:
        """``texture`` as this episode's plate looks: shadowed, dusty and worn, or as it is."""
        if not self.marks_pad:
            return texture
        return texture.look(
            self.pad_shadow,
            self.pad_shadow_angle,
            self.pad_shadow_edge,
            self.pad_wear,
            self.pad_wear_seed,
        )

    def apply(self, image: np.ndarray, rng: np.random.Generator) -> np.ndarray:
        if self.identity:
            return image
        if (self.brightness, self.contrast, self.gamma) != (0.0, 1.0, 1.0):
            levels = np.arange(256) / 255.0
            levels = np.clip((levels - 0.5) * self.contrast + 0.5 + self.brightness, 0, 1)
            image = cv2.LUT(image, (levels**self.gamma * 255 + 0.5).astype(np.uint8))
        if self.blur_sigma > 0:
            image = cv2.GaussianBlur(image, (0, 0), self.blur_sigma)
        if self.noise_std > 0:
            noisy = image + rng.normal(0.0, self.noise_std, image.shape)
            image = np.clip(noisy, 0, 255).astype(np.uint8)
        return image


@dataclass(frozen=True)
class Glint:
    """The sun's specular reflection on water (drawn by the camera tier's renderer)."""

    sun: tuple[float, float, float]
    """Unit vector towards the sun, world frame."""
    strength: float
    """Peak brightness added, as a fraction of full white."""
    slope: float
    """RMS slope of the water's facets."""


@dataclass
class DeckView:
    """Where the platform is now, and what it looks like."""

    position: np.ndarray
    """Pad centre in the world, m."""
    rotation: np.ndarray
    """Deck-to-world rotation."""
    texture: DeckTexture
    hull: tuple[Box, ...]


class Renderer:
    """Draws what one camera sees. Reusable across frames and worlds."""

    def __init__(self, camera: CameraConfig) -> None:
        self.camera = camera
        self.ss = camera.supersample
        self.size = (camera.width * self.ss, camera.height * self.ss)
        self.K = camera.intrinsics(self.ss)
        self.K_inv = np.linalg.inv(self.K)
        w, h = self.size
        self.corners = np.array([[0, 0, 1], [w - 1, 0, 1], [0, h - 1, 1], [w - 1, h - 1, 1.0]])
        self._pixels = None  # homogeneous pixel grid, built when a frame needs per-pixel work

    @property
    def pixels(self) -> np.ndarray:
        if self._pixels is None:
            w, h = self.size
            ys, xs = np.mgrid[0:h, 0:w].astype(np.float64)
            self._pixels = np.stack([xs, ys, np.ones_like(xs)], axis=-1)
        return self._pixels

    # ------------------------------------------------------------------ public

    def render(
        self,
        centre: np.ndarray,
        rotation: np.ndarray,
        ground: Texture,
        time: float,
        deck: DeckView | None = None,
        ground_height: float = 0.0,
        effects: ImageEffects | None = None,
        rng: np.random.Generator | None = None,
        glint: Glint | None = None,
    ) -> np.ndarray:
        """The camera image (uint8, grey HxW or BGR HxWx3) for a camera at ``centre``;
        ``glint`` adds the sun's glint where the ground is water."""
        grey = self.camera.grey
        world_to_cam = rotation.T
        image = self._ground(centre, world_to_cam, ground, time, ground_height, grey, glint)
        if deck is not None:
            self._hull(image, centre, world_to_cam, deck, grey)
            self._deck(image, centre, world_to_cam, deck, grey, effects)
        if self.ss > 1:
            image = cv2.resize(
                image, (self.camera.width, self.camera.height), interpolation=cv2.INTER_AREA
            )
        if effects is not None:
            image = effects.apply(image, rng if rng is not None else np.random.default_rng(0))
        return image

    # ------------------------------------------------------------------ layers

    def _ray_dot(self, world_to_cam, normal):
        """w such that pixel·w is the ray direction's component along ``normal`` (× depth)."""
        return self.K_inv.T @ (world_to_cam @ normal)

    def _ground(self, centre, world_to_cam, texture, time, height, grey, glint=None):
        w, h = self.size
        w_dot = np.empty(3)
        # Whether some pixels do not see the plane (a horizon in view).
        horizon = _sees_horizon(self.K_inv, world_to_cam, float(w), float(h), w_dot)
        first_row = 0
        if horizon:
            # Rows with any ground in them: the ray's downward component is linear in x, so
            # a row sees ground if it does at its first or last column.
            rows = np.arange(h)
            left = rows * w_dot[1] + w_dot[2]
            sees = np.minimum(left, left + (w - 1) * w_dot[0]) < 0
            if not sees.any():
                return self._sky_and_haze(None, centre, world_to_cam, w_dot, height, grey, h)
            first_row = int(np.argmax(sees))
        roi = (0, first_row, w, h - first_row)
        layers = [(0.0, 0.0, 0.0)]
        if texture.water:
            layers = [
                (WATER_DRIFT[0][0] * time, WATER_DRIFT[0][1] * time, 0.0),
                (WATER_DRIFT[1][0] * time, WATER_DRIFT[1][1] * time, WATER_TURN),
            ]
        image = None
        for dx, dy, turn in layers:
            c, s = math.cos(turn), math.sin(turn)
            layer = self._textured_plane(
                centre,
                world_to_cam,
                texture.pyramid(grey),
                texture.metres_per_texel,
                np.array([c, s, 0.0]),
                np.array([-s, c, 0.0]),
                np.array([dx, dy, height]),
                per_pixel=horizon,
                tiled=texture,
                roi=roi,
            )
            image = layer if image is None else cv2.addWeighted(image, 0.5, layer, 0.5, 0.0)
        if glint is not None and texture.water:
            image = self._glint(image, world_to_cam, glint, first_row)
        if horizon:
            image = self._sky_and_haze(image, centre, world_to_cam, w_dot, height, grey, first_row)
        return image

    def _glint(self, image, world_to_cam, glint: Glint, first_row):
        """Water rows from ``first_row`` down plus the sun's glint: facets tilted to mirror
        the sun into the lens are as likely as a Gaussian of the facets' slopes gives
        (Cox & Munk), and only the texture's bright crests glitter."""
        w, h = self.size
        x = np.arange(w, dtype=np.float32)
        y = np.arange(first_row, h, dtype=np.float32)[:, None]
        m = (self.K_inv.T @ world_to_cam).astype(np.float32)
        rays = [m[0, j] * x + m[1, j] * y + m[2, j] for j in range(3)]
        norm = np.sqrt(rays[0] ** 2 + rays[1] ** 2 + rays[2] ** 2)
        # The facet normal that mirrors the view ray into the sun bisects sun and -ray.
        half = [np.float32(glint.sun[j]) - rays[j] / norm for j in range(3)]
        tilt2 = (half[0] ** 2 + half[1] ** 2) / np.maximum(half[2] ** 2, 1e-12)
        chance = np.exp(-tilt2 / np.float32(glint.slope**2)) * (rays[2] < 0)
        surface = image.astype(np.float32)
        luma = surface if surface.ndim == 2 else surface.mean(axis=2)
        sparkle = (luma / max(float(luma.max()), 1.0)) ** 2
        added = np.float32(255.0 * glint.strength) * chance * sparkle
        if surface.ndim == 3:
            added = added[..., None]
        return np.clip(surface + added + 0.5, 0, 255).astype(np.uint8)

    def _textured_plane(
        self,
        centre,
        world_to_cam,
        pyramid,
        texel,
        e1,
        e2,
        origin,
        *,
        per_pixel: bool,
        tiled=None,
        roi=None,
        extent=None,
    ):
        """Warp a mip-mapped plane texture into the image (or into ``roi`` = x, y, w, h).

        The plane point for texel (c, r) is origin + (c·texel)·e1 − (r·texel)·e2 (+ the
        ``extent`` offset that puts the image centre at the origin for the deck).

        A repeating texture passes itself as ``tiled``: its levels repeated over larger
        images. A bounded one (the deck, BGRA) is sampled with a zero border, which gives
        colours premultiplied by coverage and, in its alpha channel, the coverage itself
        (edges one pixel wide, anti-aliased).
        """
        wrap = tiled is not None
        period = (pyramid[0].shape[1] * texel, pyramid[0].shape[0] * texel) if wrap else (0.0, 0.0)
        offset_u, offset_v = extent if extent is not None else (0.0, 0.0)
        x0, y0, w, h = roi if roi is not None else (0, 0, *self.size)
        G = np.empty((3, 3))
        lod_min, lod_max, lod_mean = _plane_map(
            self.K,
            world_to_cam,
            centre,
            origin,
            e1,
            e2,
            texel,
            offset_u,
            offset_v,
            period[0],
            period[1],
            float(x0),
            float(y0),
            float(w),
            float(h),
            G,
        )
        top = len(pyramid) - 1
        grey = self.camera.grey
        if not per_pixel and lod_max - lod_min <= 1.0:
            return self._trilinear_fast(pyramid, tiled, G, w, h, lod_mean, grey)
        lod = self._lod(G, w, h)

        def sample(level, r0=0, r1=h):
            # Rows r0..r1 of the window only: a level of a per-pixel lookup is needed in a
            # band of rows (towards a horizon the footprint grows with the row).
            band = G @ np.array([[1.0, 0.0, 0.0], [0.0, 1.0, r0], [0.0, 0.0, 1.0]]) if r0 else G
            if wrap:
                return self._warp_tiled(
                    pyramid, lambda lv: tiled.tiled_level(grey, lv), level, band, w, r1 - r0
                )
            return self._warp_level(pyramid[level], level, band, w, r1 - r0)

        return self._trilinear(sample, top, lod)

    def _trilinear_fast(self, pyramid, tiled, G, w, h, lod, grey):
        """Mip lookup with one level of detail for the whole window (the common case).

        The two level maps come from one compiled call; then just the warps and a blend.
        """
        top = len(pyramid) - 1
        lod = min(max(lod, 0.0), float(top))
        if self.camera.mip_filter == "nearest":
            lod = float(round(lod))
        lo = int(lod)
        hi = min(lo + 1, top)
        frac = lod - lo
        shifts = tiled.tile_shifts(grey) if tiled is not None else _NO_SHIFTS[: top + 1]
        maps = np.empty((2, 3, 3))
        _level_maps(G, lo, hi, shifts, maps)
        blend = frac >= 0.05 and hi != lo
        warps = []
        for k, level in enumerate((lo, hi) if blend else (lo,)):
            if tiled is not None:
                source, border = tiled.tiled_level(grey, level), cv2.BORDER_WRAP
            else:
                source, border = pyramid[level], cv2.BORDER_CONSTANT
            warps.append(
                cv2.warpPerspective(
                    source,
                    maps[k],
                    (w, h),
                    flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
                    borderMode=border,
                    borderValue=0,
                )
            )
        if not blend:
            return warps[0]
        return cv2.addWeighted(warps[0], 1 - frac, warps[1], frac, 0.0)

    def _trilinear(self, sample, top, lod):
        """Blend, per pixel, the two mip levels around each pixel's ``lod`` (an array)."""
        lod = np.clip(lod, 0, top).astype(np.float32)
        acc = None
        for level in range(int(np.floor(lod.min())), int(np.ceil(lod.max())) + 1):
            weight = np.clip(1.0 - np.abs(lod - level), 0, 1)
            rows = np.flatnonzero(weight.max(axis=1) > 0)
            if not rows.size:
                continue
            r0, r1 = int(rows[0]), int(rows[-1]) + 1
            warped = sample(level, r0, r1).astype(np.float32)
            weight = weight[r0:r1]
            if warped.ndim == 3:
                weight = weight[..., None]
            if acc is None:
                acc = np.zeros(lod.shape + warped.shape[2:], np.float32)
            acc[r0:r1] += warped * weight
        return np.clip(acc + 0.5, 0, 255).astype(np.uint8)

    @staticmethod
    def _to_level(level: int, shift_x: float = 0.0, shift_y: float = 0.0) -> np.ndarray:
        """Level-0 texel → level-``level`` texel coordinates (box mip-maps: centre-aligned)."""
        s = 2.0**-level
        return np.array(
            [[s, 0.0, 0.5 * s - 0.5 + shift_x], [0.0, s, 0.5 * s - 0.5 + shift_y], [0.0, 0.0, 1.0]]
        )

    def _warp_level(self, source, level, G, w, h):
        """Sample ``source`` (mip ``level``) through the pixel → level-0 texel map ``G``."""
        M = self._to_level(level) @ G
        return cv2.warpPerspective(
            source,
            M,
            (w, h),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_CONSTANT,
            borderValue=0,
        )

    def _warp_tiled(self, pyramid, tiled, level, G, w, h):
        """Sample a repeating texture from its tiled level.

        The plane origin was moved to within one period of the point under the camera,
        so shifting by half the tiles puts the view in the middle of the tiled image.
        """
        period_r, period_c = pyramid[level].shape[:2]
        source = tiled(level)
        shift_x = (source.shape[1] // period_c // 2) * period_c
        shift_y = (source.shape[0] // period_r // 2) * period_r
        M = self._to_level(level, shift_x, shift_y) @ G
        return cv2.warpPerspective(
            source,
            M,
            (w, h),
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_WRAP,
        )

    def _lod(self, G, w, h):
        """Per-pixel mip level log2(texels per pixel), from the Jacobian of pixel → texel."""
        det = abs(np.linalg.det(G))
        x = np.arange(w, dtype=np.float32)
        y = np.arange(h, dtype=np.float32)[:, None]
        depth = np.abs(np.float32(G[2, 0]) * x + np.float32(G[2, 1]) * y + np.float32(G[2, 2]))
        return 0.5 * np.log2(np.maximum(np.float32(det) / np.maximum(depth, 1e-12) ** 3, 1e-12))

    def _sky_and_haze(self, ground, centre, world_to_cam, w_dot, height, grey, first_row):
        """Sky above the horizon; distant ground fades into haze, as a camera sees it.

        ``ground`` holds the image rows from ``first_row`` down (None: no ground in view).
        """
        w, h = self.size
        x = np.arange(w, dtype=np.float32)
        y = np.arange(h, dtype=np.float32)[:, None]
        # World ray direction of pixel (x, y): columns of (K⁻¹ᵀ R_wc) weighted by (x, y, 1).
        m = (self.K_inv.T @ world_to_cam).astype(np.float32)
        rays = [m[0, j] * x + m[1, j] * y + m[2, j] for j in range(3)]
        norm = np.sqrt(rays[0] ** 2 + rays[1] ** 2 + rays[2] ** 2)
        t = np.clip(rays[2] / norm, 0, 1)[..., None]
        sky = SKY_HORIZON_BGR.astype(np.float32) * (1 - t) + SKY_ZENITH_BGR.astype(np.float32) * t
        haze_colour = SKY_HORIZON_BGR.astype(np.float32)
        if grey:
            to_grey = np.array([0.114, 0.587, 0.299], np.float32)
            sky = sky @ to_grey
            haze_colour = haze_colour @ to_grey
        out = sky
        if ground is not None:
            dots = np.float32(w_dot[0]) * x + np.float32(w_dot[1]) * y + np.float32(w_dot[2])
            dots = dots[first_row:]
            hits = dots < 0
            distance = (height - centre[2]) / np.minimum(dots, -1e-12) * norm[first_row:]
            haze = 1.0 - np.exp(-np.where(hits, distance, np.inf) / HAZE_DISTANCE)
            if not grey:
                haze, hits = haze[..., None], hits[..., None]
            below = ground * (1 - haze) + haze_colour * haze
            out[first_row:] = np.where(hits, below, out[first_row:])
        return np.clip(out + 0.5, 0, 255).astype(np.uint8)

    def _hull(self, image, centre, world_to_cam, deck: DeckView, grey):
        """Solid boxes under the deck, drawn far to near (painter's algorithm)."""
        faces = []
        for box in deck.hull:
            half = np.asarray(box.size) / 2
            c = np.asarray(box.center)
            for axis in range(3):
                for sign in (-1.0, 1.0):
                    normal_local = np.zeros(3)
                    normal_local[axis] = sign
                    face_centre = c + normal_local * half
                    u_axis, v_axis = [a for a in range(3) if a != axis]
                    quad = []
                    for su, sv in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                        q = face_centre.copy()
                        q[u_axis] += su * half[u_axis]
                        q[v_axis] += sv * half[v_axis]
                        quad.append(q)
                    world = deck.position + np.asarray(quad) @ deck.rotation.T
                    normal = deck.rotation @ normal_local
                    if (world.mean(0) - centre) @ normal >= 0:
                        continue  # back face
                    light = 0.75 + 0.25 * normal[2] + 0.1 * normal[0]
                    faces.append((np.linalg.norm(world.mean(0) - centre), world, box.shade * light))
        faces.sort(key=lambda f: -f[0])
        for _, world, shade in faces:
            cam = (world - centre) @ world_to_cam.T
            poly = _clip_near(cam)
            if len(poly) < 3:
                continue
            pix = poly @ self.K.T
            pix = pix[:, :2] / pix[:, 2:3]
            value = 255 * shade
            colour = value if grey else (value, value * 0.97, value * 0.95)
            cv2.fillConvexPoly(
                image, np.round(pix * 16).astype(np.int32), colour, cv2.LINE_AA, shift=4
            )

    def _deck(self, image, centre, world_to_cam, deck: DeckView, grey, effects=None):
        tex = deck.texture if effects is None else effects.deck_look(deck.texture)
        w, h = self.size
        status, x0, y0, x1, y1 = _deck_window(
            self.K,
            world_to_cam,
            centre,
            deck.position,
            deck.rotation,
            tex.size[0] / 2,
            tex.size[1] / 2,
            w,
            h,
        )
        if status == 0:
            return  # out of view, or the camera is below the deck plane
        per_pixel = status == 2  # part of the deck is behind the camera
        roi = (x0, y0, x1 - x0, y1 - y0)
        texel = tex.metres_per_texel
        pyramid = tex.pyramid()
        rows, cols = pyramid[0].shape[:2]
        extent = (-(cols / 2 - 0.5) * texel, (rows / 2 - 0.5) * texel)
        e1, e2 = deck.rotation[:, 0], deck.rotation[:, 1]
        bgra = self._textured_plane(
            centre,
            world_to_cam,
            pyramid,
            texel,
            e1,
            e2,
            deck.position,
            per_pixel=per_pixel,
            roi=roi,
            extent=extent,
        )
        if per_pixel:
            # Pixels whose rays miss the deck plane in front of the camera see no deck.
            in_front = self.pixels @ self._ray_dot(world_to_cam, deck.rotation[:, 2]) < 0
            bgra = bgra * in_front[..., None].astype(np.uint8)
        if effects is not None and effects.shades_pad:
            # The colours are premultiplied by the coverage (alpha), so the offset is too.
            shaded = bgra.astype(np.float32)
            coverage = shaded[..., 3:] / 255.0
            shaded[..., :3] = shaded[..., :3] * effects.pad_gain + effects.pad_offset * coverage
            bgra = np.clip(shaded, 0, 255).astype(np.uint8)
        target = image[y0 : y0 + roi[3], x0 : x0 + roi[2]]
        _composite(target.reshape(target.shape[:2] + (-1,)), bgra)


@njit(cache=True)
def _deck_window(K, world_to_cam, centre, position, rotation, lx, ly, w, h):
    """Where the deck plate falls in the image: (status, x0, y0, x1, y1).

    status 0: not visible (camera under the deck plane, or plate out of view);
    1: inside the window; 2: part of the plate is behind the camera (whole image).
    """
    rel = centre - position
    if rel[0] * rotation[0, 2] + rel[1] * rotation[1, 2] + rel[2] * rotation[2, 2] <= 0.0:
        return 0, 0, 0, 0, 0
    xmin, ymin, xmax, ymax = 1e18, 1e18, -1e18, -1e18
    for sx, sy in ((-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)):
        cam = np.zeros(3)
        for r in range(3):
            world = position[r] + rotation[r, 0] * sx * lx + rotation[r, 1] * sy * ly
            for c in range(3):
                cam[c] += world_to_cam[c, r] * (world - centre[r])
        if cam[2] <= NEAR:
            return 2, 0, 0, w, h
        u = (K[0, 0] * cam[0] + K[0, 2] * cam[2]) / cam[2]
        v = (K[1, 1] * cam[1] + K[1, 2] * cam[2]) / cam[2]
        xmin, xmax = min(xmin, u), max(xmax, u)
        ymin, ymax = min(ymin, v), max(ymax, v)
    x0 = max(0, int(math.floor(xmin)) - 1)
    y0 = max(0, int(math.floor(ymin)) - 1)
    x1 = min(w, int(math.ceil(xmax)) + 2)
    y1 = min(h, int(math.ceil(ymax)) + 2)
    if x1 <= x0 or y1 <= y0:
        return 0, 0, 0, 0, 0
    return 1, x0, y0, x1, y1


@njit(cache=True)
def _composite(target, bgra):
    """target ← target·(1 − alpha) + colour, in place.

    ``bgra`` is the deck warped with a transparent border: its colours are already
    weighted by their coverage, its alpha is the coverage. A grey target takes channel 0.
    """
    for y in range(target.shape[0]):
        for x in range(target.shape[1]):
            keep = 1.0 - bgra[y, x, 3] * (1.0 / 255.0)
            for c in range(target.shape[2]):
                value = target[y, x, c] * keep + bgra[y, x, c] + 0.5
                target[y, x, c] = min(max(value, 0.0), 255.0)


_NO_SHIFTS = np.zeros((32, 2))


@njit(cache=True)
def _sees_horizon(K_inv, world_to_cam, w, h, w_dot):
    """Fill ``w_dot`` (pixel·w_dot = world-up component of the pixel's ray) and say whether
    any image corner looks at or above the horizon of the ground plane."""
    for i in range(3):
        w_dot[i] = (
            K_inv[0, i] * world_to_cam[0, 2]
            + K_inv[1, i] * world_to_cam[1, 2]
            + K_inv[2, i] * world_to_cam[2, 2]
        )
    for px, py in ((0.0, 0.0), (w - 1.0, 0.0), (0.0, h - 1.0), (w - 1.0, h - 1.0)):
        if px * w_dot[0] + py * w_dot[1] + w_dot[2] >= 0.0:
            return True
    return False


@njit(cache=True)
def _level_maps(G, lo, hi, shifts, out):
    """Pixel → texel maps of mip levels ``lo`` and ``hi`` (box mip-maps are centre-aligned,
    so level-L texel = (level-0 texel + 0.5) / 2**L − 0.5), moved by the tiling shift."""
    for k, level in enumerate((lo, hi)):
        s = 0.5**level
        tx = 0.5 * s - 0.5 + shifts[level, 0]
        ty = 0.5 * s - 0.5 + shifts[level, 1]
        for j in range(3):
            out[k, 0, j] = s * G[0, j] + tx * G[2, j]
            out[k, 1, j] = s * G[1, j] + ty * G[2, j]
            out[k, 2, j] = G[2, j]


@njit(cache=True)
def _mat3(a, b):
    out = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            out[i, j] = a[i, 0] * b[0, j] + a[i, 1] * b[1, j] + a[i, 2] * b[2, j]
    return out


@njit(cache=True)
def _det3(m):
    return (
        m[0, 0] * (m[1, 1] * m[2, 2] - m[1, 2] * m[2, 1])
        - m[0, 1] * (m[1, 0] * m[2, 2] - m[1, 2] * m[2, 0])
        + m[0, 2] * (m[1, 0] * m[2, 1] - m[1, 1] * m[2, 0])
    )


@njit(cache=True)
def _plane_map(
    K,
    world_to_cam,
    centre,
    origin,
    e1,
    e2,
    texel,
    offset_u,
    offset_v,
    period_u,
    period_v,
    x0,
    y0,
    w,
    h,
    G,
):
    """Pixel → level-0 texel homography ``G`` of a textured plane, and its mip levels.

    Plane point of texel (c, r): origin + (c·texel + offset_u)·e1 − (r·texel − offset_v)·e2.
    For a periodic texture (period > 0) the origin first moves by whole periods to lie
    under the camera, which keeps texel coordinates small (warps use 16-bit integer
    parts). Returns the smallest, largest and mean log2 footprint (texels per pixel) over
    the corners and centre of the w × h window at (x0, y0). Compiled: this is the
    per-frame, per-plane arithmetic, dozens of tiny matrix operations.
    """
    ox, oy, oz = origin[0], origin[1], origin[2]
    if period_u > 0.0:
        rx, ry, rz = centre[0] - ox, centre[1] - oy, centre[2] - oz
        ku = math.floor((rx * e1[0] + ry * e1[1] + rz * e1[2]) / period_u) * period_u
        kv = math.floor(-(rx * e2[0] + ry * e2[1] + rz * e2[2]) / period_v) * period_v
        ox += e1[0] * ku - e2[0] * kv
        oy += e1[1] * ku - e2[1] * kv
        oz += e1[2] * ku - e2[2] * kv
    # Columns of (plane @ texel_to_plane) in world, relative to the camera centre.
    cols = np.empty((3, 3))
    for r in range(3):
        a, b = e1[r], e2[r]
        o = (ox, oy, oz)[r] - centre[r]
        cols[r, 0] = a * texel
        cols[r, 1] = -b * texel
        cols[r, 2] = a * offset_u + b * offset_v + o
    H = _mat3(K, _mat3(world_to_cam, cols))
    for j in range(3):
        H[0, j] -= x0 * H[2, j]
        H[1, j] -= y0 * H[2, j]
    det_h = _det3(H)
    inv = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            r1, r2 = (c + 1) % 3, (c + 2) % 3
            c1, c2 = (r + 1) % 3, (r + 2) % 3
            inv[r, c] = (H[r1, c1] * H[r2, c2] - H[r1, c2] * H[r2, c1]) / det_h
    G[:, :] = inv
    det = abs(1.0 / det_h)
    lo, hi, total = 1e9, -1e9, 0.0
    for px, py in (
        (0.0, 0.0),
        (w - 1.0, 0.0),
        (0.0, h - 1.0),
        (w - 1.0, h - 1.0),
        ((w - 1.0) / 2, (h - 1.0) / 2),
    ):
        depth = abs(inv[2, 0] * px + inv[2, 1] * py + inv[2, 2])
        level = 0.5 * math.log2(max(det / max(depth, 1e-12) ** 3, 1e-12))
        lo, hi, total = min(lo, level), max(hi, level), total + level
    return lo, hi, total / 5.0


def _clip_near(cam: np.ndarray) -> np.ndarray:
    """Clip a polygon (camera frame) to z > NEAR (Sutherland–Hodgman against one plane)."""
    out = []
    n = len(cam)
    for i in range(n):
        a, b = cam[i], cam[(i + 1) % n]
        a_in, b_in = a[2] > NEAR, b[2] > NEAR
        if a_in:
            out.append(a)
        if a_in != b_in:
            t = (NEAR - a[2]) / (b[2] - a[2])
            out.append(a + t * (b - a))
    return np.asarray(out)
