"""The simulated world: ``n`` independent copies of drone + platform + ground, stepped together.

A :class:`World` advances time and answers "what does this camera see now" and "where is
everything". Tasks, the classic pipeline and videos all use it; nothing here knows of
rewards or agents.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, replace

import numpy as np

from deckland.sim.camera import CameraConfig, camera_profile
from deckland.sim.camera_tier import CameraTier, Motion, TierEpisode, camera_tier
from deckland.sim.markers import FIDUCIAL_SIZE, MARKERS, PAD_SIZE, deck_size_for, deck_texture
from deckland.sim.platforms import make_platform
from deckland.sim.render import DeckView, ImageEffects, Renderer
from deckland.sim.texture_sets import get_texture
from deckland.sim.textures import Texture
from deckland.sim.vehicle import ATT, RATES, VEL, VehicleConfig, Vehicles
from deckland.sim.wind import WindConfig

TIER_STREAM = 1
"""Second word of the camera tier's seed: its draws never touch the images' own stream."""
LEG_CLEARANCE = 0.1
"""Height of the body (and cameras) above the surface the drone stands on, m."""
CLOSING_SPEED = 3.0
"""m/s: a bound on how fast the gap to a moving floor closes (the drone's 0.5 m/s descent
and its gusts, plus the deck's heave, whose RMS speed is 0.66 m/s in sea state 5)."""
FLOOR_MARGIN = 0.5
"""m: the gap left when the floor is next read (it covers the deck's height above the
water, where a drone flies from the water onto the deck)."""


@dataclass(frozen=True)
class WorldConfig:
    """Everything that defines a world apart from its per-episode randomness."""

    platform: str = "static"
    """Platform name (see ``deckland.sim.platforms.PLATFORMS``)."""
    marker: str = "mbzirc"
    """``mbzirc``, ``mbzirc-corrupted``, ``aruco`` or ``apriltag``."""
    marker_size: float | None = None
    """Marker side in m; None: 1.485 m for the pad, 0.30 m for fiducials."""
    camera: str = "qlab"
    """Camera profile name (``qlab`` or ``ardrone``)."""
    bottom_camera: CameraConfig | None = None
    """Overrides the profile's bottom camera."""
    front_camera: CameraConfig | None = None
    """Overrides the profile's front camera."""
    vehicle: VehicleConfig = field(default_factory=VehicleConfig)
    """Drone model parameters."""
    command_noise: bool = True
    """Add uniform noise to every set-point at each physics step."""
    drift: bool = True
    """Add a slowly redrawn drift to the set-points."""
    wind: WindConfig = field(default_factory=WindConfig)
    """The air: calm by default (see ``deckland.sim.wind``)."""
    aerodynamics: bool = False
    """Drag and ground effect in calm air too; any wind turns them on."""
    gimbal: bool = False
    """The bottom camera on a two-axis gimbal, level whatever the drone's roll and pitch
    (``CameraConfig.gimbal``); False: the profile's mount, fixed to the body."""
    camera_tier: CameraTier | str | None = None
    """The real-camera model on every frame: None or ``"off"`` (clean frames), ``"real"``
    (the calibrated AR.Drone 2 front camera) or a ``CameraTier`` (see
    ``deckland.sim.camera_tier``); stored as the ``CameraTier`` or None."""

    def __post_init__(self) -> None:
        object.__setattr__(self, "camera_tier", camera_tier(self.camera_tier))
        if self.marker not in MARKERS:
            raise ValueError(f"unknown marker {self.marker!r}; valid markers: {', '.join(MARKERS)}")
        if self.marker_size is not None and not self.marker_size > 0:
            raise ValueError(f"marker_size must be > 0 m, got {self.marker_size}")
        camera_profile(self.camera)

    @property
    def resolved_marker_size(self) -> float:
        if self.marker_size is not None:
            return float(self.marker_size)
        return PAD_SIZE if self.marker.startswith("mbzirc") else FIDUCIAL_SIZE


class World:
    """``n`` worlds with one configuration: drones, platforms, ground textures, time."""

    def __init__(self, n: int, config: WorldConfig | None = None) -> None:
        self.n = n
        self.config = config = config or WorldConfig()
        self.vehicles = Vehicles(
            n,
            config.vehicle,
            noise=config.command_noise,
            drift=config.drift,
            wind=config.wind,
            aerodynamics=config.aerodynamics,
            clearance=LEG_CLEARANCE,
        )
        deck = deck_size_for(
            config.marker, config.resolved_marker_size, platform_deck_size(config.platform)
        )
        self.platform = make_platform(config.platform, n, deck)
        self.deck_texture = deck_texture(config.marker, config.resolved_marker_size, deck)
        profile = camera_profile(config.camera)
        bottom = config.bottom_camera or profile["bottom"]
        if config.gimbal:
            bottom = replace(bottom, gimbal=True)
        self.cameras = {"bottom": bottom, "front": config.front_camera or profile["front"]}
        self._renderers: dict[str, Renderer] = {}
        self.time = np.zeros(n)
        self._pad_cache = None
        self.textures: list[Texture | None] = [None] * n
        self.texture_names: list[str | None] = [None] * n
        """The names ``reset`` was given (``get_texture`` rebuilds each texture from it)."""
        self.effects: list[ImageEffects | None] = [None] * n
        self.image_rngs = [np.random.default_rng(i) for i in range(n)]
        self.camera_tier = config.camera_tier
        if self.camera_tier is not None:
            self.tier_rngs = [np.random.default_rng((i, TIER_STREAM)) for i in range(n)]
            self.tier_episodes = [self.camera_tier.nominal_episode()] * n
        self.touched = np.zeros(n, bool)
        """Whether each drone has touched a surface this episode; then, for its first touch:"""
        self.impact_speed = np.full(n, np.nan)
        """its speed towards the surface it met (m/s; the deck's motion counted),"""
        self.touchdown_tilt = np.full(n, np.nan)
        """the deck's tilt from level (°),"""
        self.touchdown_offset = np.full((n, 2), np.nan)
        """where it came down in the deck's frame (m from the pad centre),"""
        self.touchdown_on_pad = np.zeros(n, bool)
        """and whether that was on the marker."""

    # ------------------------------------------------------------------ episode control

    def reset(
        self,
        index: np.ndarray,
        rng: np.random.Generator,
        uav_position: np.ndarray,
        uav_yaw: np.ndarray,
        textures: list[str],
        effects: list[ImageEffects | None],
    ):
        """Start episodes for worlds ``index``: time 0, new platform phases, drones placed."""
        index = np.asarray(index)
        self.time[index] = 0.0
        self.touched[index] = False
        self.impact_speed[index] = np.nan
        self.touchdown_tilt[index] = np.nan
        self.touchdown_offset[index] = np.nan
        self.touchdown_on_pad[index] = False
        self.platform.reset(index, rng)
        self._pad_cache = None
        seeds = rng.integers(0, 2**63, len(index), dtype=np.uint64)
        self.vehicles.reset(index, uav_position, uav_yaw, seeds)
        for k, i in enumerate(index):
            self.textures[i] = get_texture(textures[k])
            self.texture_names[i] = textures[k]
            self.effects[i] = effects[k]
            seed = int(rng.integers(0, 2**63))
            self.image_rngs[i] = np.random.default_rng(seed)
            if self.camera_tier is not None:
                # Seeded from the images' seed, so the tier adds no draw to ``rng``.
                self.tier_rngs[i] = np.random.default_rng((seed, TIER_STREAM))
                self.tier_episodes[i] = self.camera_tier.episode(self.tier_rngs[i])

    TOUCHDOWN = (
        "touched",
        "impact_speed",
        "touchdown_tilt",
        "touchdown_offset",
        "touchdown_on_pad",
    )

    def get_state(self) -> dict:
        """Everything that changes as the worlds run, as plain data (arrays, names,
        numbers), so that a saved run continues exactly and does not depend on these
        classes' pickled layout."""
        state = {
            "time": self.time.copy(),
            **{name: getattr(self, name).copy() for name in self.TOUCHDOWN},
            "vehicles": self.vehicles.get_state(),
            "platform": self.platform.get_state(),
            "textures": list(self.texture_names),
            "effects": [None if e is None else asdict(e) for e in self.effects],
            "image_rngs": [rng.bit_generator.state for rng in self.image_rngs],
        }
        if self.camera_tier is not None:
            state["camera_tier"] = {
                "episodes": [asdict(e) for e in self.tier_episodes],
                "rngs": [rng.bit_generator.state for rng in self.tier_rngs],
            }
        return state

    def set_state(self, state: dict) -> None:
        """Continue from :meth:`get_state` of a world with the same configuration."""
        self.time[...] = state["time"]
        for name in self.TOUCHDOWN:
            getattr(self, name)[...] = state[name]
        self.vehicles.set_state(state["vehicles"])
        self.platform.set_state(state["platform"])
        self.texture_names = list(state["textures"])
        self.textures = [None if name is None else get_texture(name) for name in self.texture_names]
        self.effects = [None if e is None else ImageEffects(**e) for e in state["effects"]]
        for rng, saved in zip(self.image_rngs, state["image_rngs"], strict=True):
            rng.bit_generator.state = saved
        if self.camera_tier is not None:
            tier = state["camera_tier"]
            self.tier_episodes = [
                TierEpisode(e["exposure"], e["gain"], tuple(e["sun"])) for e in tier["episodes"]
            ]
            for rng, saved in zip(self.tier_rngs, tier["rngs"], strict=True):
                rng.bit_generator.state = saved
        self._pad_cache = None

    def advance(
        self,
        command: np.ndarray,
        seconds: float | np.ndarray,
        record: np.ndarray | None = None,
        record_every: int = 1,
    ) -> np.ndarray:
        """Hold heading-frame set-points ``command`` (n, 4) for ``seconds``.

        Returns, per world, whether the drone touched the deck or the ground.
        """
        step = self.platform.floor_refresh
        if step is None or record is not None:
            return self._advance(command, np.broadcast_to(seconds, (self.n,)), record, record_every)
        # A heaving deck or sea moves within a move: the floor is read again as often as
        # the gap to it could close, at least every `step` close by (far above, a move
        # goes in one piece). Pieces are whole physics steps, so the world's clock and
        # the drones' stay together.
        dt = self.vehicles.dt
        remaining = np.array(np.broadcast_to(seconds, (self.n,)), dtype=np.float64)
        contact = np.zeros(self.n, bool)
        while np.any(remaining > 1e-9):
            gap = self.uav_position[:, 2] - self.floor_height()
            closes_in = np.floor((gap - FLOOR_MARGIN) / CLOSING_SPEED / dt) * dt
            piece = np.minimum(remaining, np.maximum(step, closes_in))
            contact |= self._advance(command, piece, None, 1)
            remaining -= piece
        return contact

    def _advance(self, command, seconds, record, record_every) -> np.ndarray:
        floor = self.floor_height()
        contact = self.vehicles.advance(command, seconds, floor, record, record_every)
        if np.any(contact):
            self._record_touchdown(np.flatnonzero(contact & ~self.touched))
        self.time += seconds
        self._pad_cache = None
        return contact

    def _record_touchdown(self, index: np.ndarray) -> None:
        """The first touch of each drone in ``index`` this episode: its speed towards the
        surface it met, the deck's tilt then and where on the deck it came down."""
        if len(index) == 0:
            return
        at = self.time[index] + self.vehicles.contact_seconds[index]
        deck_position, deck_rotation = self.platform.deck_matrix(at, index)
        deck_velocity = self.platform.velocity(at, index)
        position = self.uav_position[index]
        local = np.einsum("nji,nj->ni", deck_rotation, position - deck_position)
        over = (np.abs(local[:, 0]) <= self.deck_texture.size[0] / 2) & (
            np.abs(local[:, 1]) <= self.deck_texture.size[1] / 2
        )
        # Towards the deck, the deck's own motion counts; on the ground or water, not.
        surface_vz = np.where(over, deck_velocity[:, 2], 0.0)
        self.touched[index] = True
        self.impact_speed[index] = surface_vz - self.vehicles.contact_vz[index]
        self.touchdown_tilt[index] = np.degrees(np.arccos(np.clip(deck_rotation[:, 2, 2], -1, 1)))
        self.touchdown_offset[index] = local[:, :2]
        half = self.deck_texture.marker_size / 2
        self.touchdown_on_pad[index] = np.all(np.abs(local[:, :2]) <= half, axis=1)

    # ------------------------------------------------------------------ queries

    def pad_pose(self, index: np.ndarray | None = None):
        """Pad centre (k, 3) and deck rotation matrices (k, 3, 3) now."""
        # Every query between two advances sees the same instant: evaluate it once.
        if self._pad_cache is None:
            self._pad_cache = self.platform.deck_matrix(self.time)
        position, rotation = self._pad_cache
        if index is None:
            return position, rotation
        return position[index], rotation[index]

    @property
    def uav_position(self) -> np.ndarray:
        return self.vehicles.position

    @property
    def uav_attitude(self) -> np.ndarray:
        return self.vehicles.attitude

    def offset(self) -> np.ndarray:
        """Pad minus UAV position in the world frame (n, 3)."""
        pad, _ = self.pad_pose()
        return pad - self.uav_position

    def height_above_deck(self) -> np.ndarray:
        pad, _ = self.pad_pose()
        return self.uav_position[:, 2] - pad[:, 2]

    def deck_coordinates(self, points: np.ndarray) -> np.ndarray:
        """World points (n, 3) in each deck's frame (origin at the pad centre)."""
        pad, rotation = self.pad_pose()
        return np.einsum("nji,nj->ni", rotation, points - pad)

    def on_deck(self, points: np.ndarray, margin: float = 0.0) -> np.ndarray:
        """Whether points (n, 3) lie over the deck plate (within ``margin``)."""
        local = self.deck_coordinates(points)
        lx, ly = self.deck_texture.size
        return (np.abs(local[:, 0]) <= lx / 2 + margin) & (np.abs(local[:, 1]) <= ly / 2 + margin)

    def on_pad(self, points: np.ndarray) -> np.ndarray:
        """Whether points (n, 3) lie over the marker itself (the landing target)."""
        local = self.deck_coordinates(points)
        half = self.deck_texture.marker_size / 2
        return (np.abs(local[:, 0]) <= half) & (np.abs(local[:, 1]) <= half)

    def surface_height(self, points: np.ndarray) -> np.ndarray:
        """The ground's or the water's height (m) under world points (n, ≥2) now."""
        return self.platform.water_height(points, self.time)

    def floor_height(self) -> np.ndarray:
        """Height the drone's body rests at: its legs on the deck under it, or on the ground
        or the water (where the waves have it now)."""
        pad, _ = self.pad_pose()
        over = self.on_deck(self.uav_position)
        return np.where(over, pad[:, 2], self.surface_height(self.uav_position)) + LEG_CLEARANCE

    # ------------------------------------------------------------------ images

    def renderer(self, camera: str) -> Renderer:
        if camera not in self.cameras:
            raise ValueError(f"unknown camera {camera!r}; valid: {', '.join(self.cameras)}")
        if camera not in self._renderers:
            self._renderers[camera] = Renderer(self.cameras[camera])
        return self._renderers[camera]

    def deck_view(self, i: int) -> DeckView:
        position, rotation = self.pad_pose()
        return DeckView(position[i], rotation[i], self.deck_texture, self.platform.shape.hull)

    def camera_pose(self, i: int, camera: str = "bottom"):
        return self.cameras[camera].pose(self.uav_position[i], self.uav_attitude[i])

    def images(self, index: np.ndarray, camera: str = "bottom") -> list[np.ndarray]:
        """What ``camera`` of each drone in ``index`` sees now."""
        renderer = self.renderer(camera)
        config = self.cameras[camera]
        centres, rotations = config.pose(self.uav_position[index], self.uav_attitude[index])
        pad, deck_rotation = self.pad_pose()
        hull = self.platform.shape.hull
        # The water is drawn as a plane at the height the waves give it under the camera.
        surface = self.surface_height(self.uav_position)
        tier = self.camera_tier
        frames = []
        for k, i in enumerate(index):
            frame = renderer.render(
                centres[k],
                rotations[k],
                self.textures[i],
                float(self.time[i]),
                DeckView(pad[i], deck_rotation[i], self.deck_texture, hull),
                ground_height=float(surface[i]),
                effects=self.effects[i],
                rng=self.image_rngs[i],
                glint=None if tier is None else tier.glint(self.tier_episodes[i]),
            )
            if tier is not None:
                motion = self._camera_motion(i, config, rotations[k], centres[k], surface[i])
                frame = tier.apply(frame, self.tier_rngs[i], self.tier_episodes[i], config, motion)
            frames.append(frame)
        return frames

    def _camera_motion(self, i, config: CameraConfig, rotation, centre, surface) -> Motion:
        """Drone ``i``'s camera's turn and travel now, in the camera frame, and the depth of
        the surface at its image centre (for the tier's motion blur)."""
        rates = self.vehicles.state[i, RATES]
        if config.gimbal:
            # The gimballed camera turns with the yaw alone, at the Euler yaw rate of the
            # body rates (not the world-z part of the body's turn, which roll adds to).
            roll, pitch = self.vehicles.state[i, ATT][:2]
            yaw_rate = (math.sin(roll) * rates[1] + math.cos(roll) * rates[2]) / math.cos(pitch)
            turn = config.body_to_camera_axes.T @ np.array([0.0, 0.0, yaw_rate])
        else:
            turn = config.body_to_camera_axes.T @ rates
        velocity = self.vehicles.state[i, VEL]
        axis = rotation[:, 2]
        below = centre[2] - surface
        depth = below / -axis[2] if axis[2] < -1e-6 and below > 0 else np.inf
        return Motion(
            tuple(turn),
            tuple(rotation.T @ velocity),
            float(depth),
        )

    def image(self, i: int, camera: str = "bottom") -> np.ndarray:
        """What ``camera`` of drone ``i`` sees now."""
        return self.images(np.array([i]), camera)[0]


def platform_deck_size(name: str) -> tuple[float, float]:
    """The nominal deck of each platform kind before fitting the marker on it."""
    if name.startswith("ugv"):
        return (1.0, 0.7)
    if name.startswith("usv"):
        return (1.35, 0.98)
    return (0.0, 0.0)
