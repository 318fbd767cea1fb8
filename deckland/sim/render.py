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

    def __post_init__(self) -> None:
        for name in ("brightness", "contrast", "gamma", "noise_std", "blur_sigma"):
            value = getattr(self, name)
            if not math.isfinite(value):
                raise ValueError(f"ImageEffects.{name} must be finite, got {value}")
        if self.contrast < 0 or self.gamma <= 0 or self.noise_std < 0 or self.blur_sigma < 0:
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


@dataclass
class DeckView:
    """Where the platform is now, and what it looks like."""

    position: np.ndarray
    """Pad centre in the world, m."""
    rotation: np.ndarray
    """Deck-to-world rotation."""
    texture: DeckTexture
    hull: tuple[Box, ...]


def _plane_matrix(origin, e1, e2, centre):
    """Columns e1, e2 and origin − camera centre: plane coordinates (u, v, 1) → camera-relative."""
    return np.column_stack([e1, e2, origin - centre])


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
    ) -> np.ndarray:
        """The camera image (uint8, grey HxW or BGR HxWx3) for a camera at ``centre``."""
        grey = self.camera.grey
        world_to_cam = rotation.T
        image = self._ground(centre, world_to_cam, ground, time, ground_height, grey)
        if deck is not None:
            self._hull(image, centre, world_to_cam, deck, grey)
            self._deck(image, centre, world_to_cam, deck, grey)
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

    def _ground(self, centre, world_to_cam, texture, time, height, grey):
        normal = np.array([0.0, 0.0, 1.0])
        w_dot = self._ray_dot(world_to_cam, normal)
        corner_dots = self.corners @ w_dot
        horizon = not np.all(corner_dots < 0)  # some pixels do not see the plane
        layers = [(0.0, 0.0, 0.0)]
        if texture.water:
            layers = [
                (WATER_DRIFT[0][0] * time, WATER_DRIFT[0][1] * time, 0.0),
                (WATER_DRIFT[1][0] * time, WATER_DRIFT[1][1] * time, WATER_TURN),
            ]
        image = None
        for dx, dy, turn in layers:
            c, s = math.cos(turn), math.sin(turn)
            e1 = np.array([c, s, 0.0])
            e2 = np.array([-s, c, 0.0])
            layer = self._textured_plane(
                centre,
                world_to_cam,
                texture.pyramid(grey),
                texture.metres_per_texel,
                e1,
                e2,
                np.array([dx, dy, height]),
                per_pixel=horizon,
                tiled=lambda level, t=texture: t.tiled_level(grey, level),
            )
            image = layer if image is None else cv2.addWeighted(image, 0.5, layer, 0.5, 0.0)
        if horizon:
            image = self._sky_and_haze(image, centre, world_to_cam, w_dot, height, grey)
        return image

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
        coverage=False,
    ):
        """Warp a mip-mapped plane texture into the image (or into ``roi`` = x, y, w, h).

        The plane point for texel (c, r) is origin + (c·texel)·e1 − (r·texel)·e2 (+ the
        ``extent`` offset that puts the image centre at the origin for the deck).

        A repeating texture passes ``tiled(level)``, its level repeated over a larger
        image. A bounded one (the deck) is sampled with a zero border, which gives colours
        premultiplied by coverage; with ``coverage`` the coverage itself is returned too
        (the bilinear warp of a mask: edges one pixel wide, anti-aliased).
        """
        wrap = tiled is not None
        if wrap:
            # Keep texel coordinates small (warps use 16-bit integer parts): move the
            # origin by whole texture periods to lie under the camera.
            period_u = pyramid[0].shape[1] * texel
            period_v = pyramid[0].shape[0] * texel
            rel = centre - origin
            origin = (
                origin
                + e1 * period_u * np.floor(rel @ e1 / period_u)
                - e2 * period_v * np.floor(-(rel @ e2) / period_v)
            )
        plane = _plane_matrix(origin, e1, e2, centre)
        offset_u, offset_v = extent if extent is not None else (0.0, 0.0)
        texel_to_plane = np.array([[texel, 0.0, offset_u], [0.0, -texel, offset_v], [0, 0, 1.0]])
        H = self.K @ world_to_cam @ plane @ texel_to_plane  # level-0 texel → pixel
        x0, y0, w, h = roi if roi is not None else (0, 0, *self.size)
        shift = np.array([[1.0, 0, -x0], [0, 1.0, -y0], [0, 0, 1]])
        H = shift @ H
        G = np.linalg.inv(H)  # pixel → level-0 texel
        lod = self._lod(G, w, h, per_pixel)
        top = len(pyramid) - 1
        sample = (
            (lambda level: self._warp_tiled(pyramid, tiled, level, G, w, h))
            if wrap
            else (lambda level: self._warp_level(pyramid[level], level, G, w, h))
        )
        colour = self._trilinear(sample, top, lod)
        if coverage:
            # The last channel is alpha: warped with a zero border it is the coverage.
            alpha = colour[..., -1].astype(np.float32) * (1.0 / 255.0)
            colour = colour[..., 0] if colour.shape[2] == 2 else colour[..., :3]
            return colour, alpha
        return colour

    def _trilinear(self, sample, top, lod):
        """Blend the two mip levels around ``lod`` (a scalar, or one value per pixel)."""
        if np.ndim(lod) == 0:
            lod = float(np.clip(lod, 0, top))
            lo = int(math.floor(lod))
            hi = min(lo + 1, top)
            frac = lod - lo
            first = sample(lo)
            if frac < 0.05 or hi == lo:
                return first
            second = sample(hi)
            return cv2.addWeighted(first, 1 - frac, second, frac, 0.0)
        lod = np.clip(lod, 0, top)
        acc = None
        for level in range(int(np.floor(lod.min())), int(np.ceil(lod.max())) + 1):
            weight = np.clip(1.0 - np.abs(lod - level), 0, 1).astype(np.float32)
            if not weight.any():
                continue
            warped = sample(level).astype(np.float32)
            if warped.ndim == 3:
                weight = weight[..., None]
            acc = warped * weight if acc is None else acc + warped * weight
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

    def _lod(self, G, w, h, per_pixel):
        """Mip level log2(texels per pixel) from the Jacobian of the pixel→texel map."""
        det = abs(np.linalg.det(G))
        if per_pixel:
            depth = self.pixels[:h, :w] @ G[2]
            footprint = np.sqrt(det / np.maximum(np.abs(depth), 1e-12) ** 3)
            return np.log2(np.maximum(footprint, 1e-6))
        corners = np.array(
            [
                [0, 0, 1],
                [w - 1, 0, 1],
                [0, h - 1, 1],
                [w - 1, h - 1, 1],
                [(w - 1) / 2, (h - 1) / 2, 1.0],
            ]
        )
        depth = np.abs(corners @ G[2])
        footprint = np.sqrt(det / depth**3)
        if footprint.max() > 2.0 * footprint.min():
            return self._lod(G, w, h, per_pixel=True)
        return float(np.log2(max(np.exp(np.mean(np.log(footprint))), 1e-6)))

    def _sky_and_haze(self, image, centre, world_to_cam, w_dot, height, grey):
        """Sky above the horizon; distant ground fades into haze, as a camera sees it."""
        px = self.pixels
        rays = px @ (self.K_inv.T @ world_to_cam)  # world ray directions (unnormalised)
        norm = np.linalg.norm(rays, axis=-1)
        elevation = rays[..., 2] / norm
        dots = px @ w_dot
        hits = dots < 0
        distance = np.where(hits, (height - centre[2]) / np.minimum(dots, -1e-12), np.inf)
        distance = distance * norm  # the dot was per unit depth; scale to metres along the ray
        t = np.clip(elevation, 0, 1)[..., None]
        sky = SKY_HORIZON_BGR * (1 - t) + SKY_ZENITH_BGR * t
        haze = 1.0 - np.exp(-np.where(hits, distance, np.inf) / HAZE_DISTANCE)
        if grey:
            sky = sky @ np.array([0.114, 0.587, 0.299])
            haze_colour = float(SKY_HORIZON_BGR @ np.array([0.114, 0.587, 0.299]))
            out = image * (1 - haze) + haze_colour * haze
            out = np.where(hits, out, sky)
        else:
            haze = haze[..., None]
            out = image * (1 - haze) + SKY_HORIZON_BGR * haze
            out = np.where(hits[..., None], out, sky)
        return np.clip(out + 0.5, 0, 255).astype(np.uint8)

    def _project(self, world_to_cam, centre, points):
        cam = (points - centre) @ world_to_cam.T
        return cam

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
            cam = self._project(world_to_cam, centre, world)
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

    def _deck(self, image, centre, world_to_cam, deck: DeckView, grey):
        tex = deck.texture
        normal = deck.rotation[:, 2]
        if (centre - deck.position) @ normal <= 0:
            return  # camera below the deck plane: the deck's top is not visible
        lx, ly = tex.size[0] / 2, tex.size[1] / 2
        corners_local = np.array([[-lx, -ly, 0], [lx, -ly, 0], [lx, ly, 0], [-lx, ly, 0.0]])
        corners = deck.position + corners_local @ deck.rotation.T
        cam = self._project(world_to_cam, centre, corners)
        w, h = self.size
        if np.all(cam[:, 2] > NEAR):
            pix = cam @ self.K.T
            pix = pix[:, :2] / pix[:, 2:3]
            x0 = int(max(0, math.floor(pix[:, 0].min()) - 1))
            y0 = int(max(0, math.floor(pix[:, 1].min()) - 1))
            x1 = int(min(w, math.ceil(pix[:, 0].max()) + 2))
            y1 = int(min(h, math.ceil(pix[:, 1].max()) + 2))
            if x1 <= x0 or y1 <= y0:
                return
            roi = (x0, y0, x1 - x0, y1 - y0)
            per_pixel = False
        else:
            roi = (0, 0, w, h)
            per_pixel = True
        texel = tex.metres_per_texel
        pyramid = tex.pyramid(grey)
        rows, cols = pyramid[0].shape[:2]
        extent = (-(cols / 2 - 0.5) * texel, (rows / 2 - 0.5) * texel)
        e1, e2 = deck.rotation[:, 0], deck.rotation[:, 1]
        plate, alpha = self._textured_plane(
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
            coverage=True,
        )
        x0, y0, rw, rh = roi
        if per_pixel:
            w_dot = self._ray_dot(world_to_cam, normal)
            alpha = alpha * (self.pixels @ w_dot < 0)
        target = image[y0 : y0 + rh, x0 : x0 + rw]
        if target.ndim == 3:
            alpha = alpha[..., None]
        # The warp's zero border already weighted the plate colours by their coverage.
        blended = target * (1 - alpha) + plate
        target[...] = np.clip(blended + 0.5, 0, 255).astype(np.uint8)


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
