"""The camera tier (sim/camera_tier.py): off it changes nothing; on, each effect does
what it says (noise, motion blur, exposure, glint), a seed repeats it, and bad
parameters are refused by name."""

import math
from dataclasses import replace

import numpy as np
import pytest

from deckland.sim.camera import CameraConfig
from deckland.sim.camera_tier import CameraTier, Motion, TierEpisode
from deckland.sim.render import DeckView
from deckland.sim.world import World, WorldConfig

# Every effect off: the tests turn on one at a time.
BARE = CameraTier(
    stream_width=None,
    exposure_time=0.0,
    defocus_sigma=0.0,
    exposure_jitter=0.0,
    gain=1.0,
    gain_jitter=0.0,
    read_noise=0.0,
    electrons_per_level=1e12,
    jpeg_quality=None,
    glint_strength=0.0,
)
SMALL = CameraConfig(320, 200, 70.0, None, "front", grey=False)


def _world(tier=None, texture="asphalt-12", platform="static", camera="qlab", n=1, seed=0):
    world = World(
        n, WorldConfig(platform=platform, camera=camera, command_noise=False, drift=False,
                       camera_tier=tier),
    )  # fmt: skip
    world.reset(np.arange(n), np.random.default_rng(seed), np.tile([[-3.0, 0.0, 2.0]], (n, 1)),
                np.zeros(n), [texture] * n, [None] * n)  # fmt: skip
    return world


def _gradients(image):
    grey = image.astype(np.float64).mean(axis=-1) if image.ndim == 3 else image.astype(float)
    return np.abs(np.diff(grey, axis=1)).mean(), np.abs(np.diff(grey, axis=0)).mean()


def test_off_the_frames_are_the_renderers_bit_for_bit():
    for texture in ("asphalt-12", "water-11"):
        plain = _world(None, texture, "usv-roll", n=2)
        off = _world("off", texture, "usv-roll", n=2)
        assert plain.camera_tier is None and off.camera_tier is None
        assert "camera_tier" not in plain.get_state()
        for camera in ("bottom", "front"):
            frames = plain.images(np.arange(2), camera)
            # By hand, as the renderer alone draws them (no glint, no tier).
            centre, rotation = plain.camera_pose(0, camera)
            pad, deck = plain.pad_pose()
            by_hand = plain.renderer(camera).render(
                centre, rotation, plain.textures[0], float(plain.time[0]),
                DeckView(pad[0], deck[0], plain.deck_texture, plain.platform.shape.hull),
                ground_height=float(plain.surface_height(plain.uav_position)[0]),
                rng=plain.image_rngs[0],
            )  # fmt: skip
            assert np.array_equal(frames[0], by_hand)
            for a, b in zip(frames, off.images(np.arange(2), camera), strict=True):
                assert np.array_equal(a, b)
            on = _world("real", texture, "usv-roll", n=2).images(np.arange(2), camera)
            assert not np.array_equal(on[0], frames[0])
    # The tier adds no draw to the episode's generator: what follows a reset is the same.
    draws = []
    for tier in (None, "real"):
        rng = np.random.default_rng(3)
        World(1, WorldConfig(camera_tier=tier)).reset(
            np.array([0]), rng, np.zeros((1, 3)), np.zeros(1), ["asphalt-12"], [None]
        )
        draws.append(rng.integers(0, 2**62))
    assert draws[0] == draws[1]


@pytest.mark.parametrize("grey_level", [60, 180])
def test_noise_raises_the_variance_by_the_models_amount(grey_level):
    tier = replace(BARE, gain=2.0, read_noise=1.5, electrons_per_level=5.0)
    flat = np.full((SMALL.height, SMALL.width, 3), grey_level, np.uint8)
    episode = TierEpisode(1.0, 2.0, (0.0, 0.0, 1.0))
    frame = tier.apply(flat, np.random.default_rng(0), episode, SMALL).astype(np.float64)
    # (read × gain)² + signal × gain / electrons, plus the rounding's 1/12.
    expected = (1.5 * 2.0) ** 2 + grey_level * 2.0 / 5.0
    assert frame.var() - 1 / 12 == pytest.approx(expected, rel=0.05)
    assert frame.mean() == pytest.approx(grey_level, abs=0.1)
    assert float(tier.noise_std(grey_level, 2.0)) ** 2 == pytest.approx(expected)
    # Through the stream each pixel averages four sensor pixels: a quarter of the variance.
    assert float(tier.noise_std(grey_level, 2.0, binned=4)) ** 2 == pytest.approx(expected / 4)


def test_a_small_frame_is_a_downsample_of_its_real_stream_so_its_noise_averages_down():
    """A QLaB 84 px frame stands for an agent's downsample of the 320 px bottom stream:
    the noise is drawn on the stream's pixels and about 3.8 × 3.8 of them average into
    each frame pixel, so the variance falls by about 14 (not the stream's own variance
    on 84 px, which would swamp a 3-pixel pad)."""
    tier = replace(BARE, small_frame_stream_width=320, gain=2.0, read_noise=1.5,
                   electrons_per_level=5.0)  # fmt: skip
    qlab = CameraConfig(84, 84, 81.0, None, "bottom")
    assert tier.stream_size(qlab) == (320, 320)
    assert replace(tier, small_frame_stream_width=None).stream_size(qlab) == (84, 84)
    flat = np.full((84, 84), 120, np.uint8)
    episode = TierEpisode(1.0, 2.0, (0.0, 0.0, 1.0))
    frame = tier.apply(flat, np.random.default_rng(0), episode, qlab).astype(np.float64)
    assert frame.shape == (84, 84)
    stream_variance = (1.5 * 2.0) ** 2 + 120 * 2.0 / 5.0
    assert stream_variance / 20 < frame.var() < stream_variance / 8
    assert frame.mean() == pytest.approx(120, abs=0.2)


def _smear(image):
    """Columns and rows over which a dot has been spread."""
    lit = image.max(axis=-1) > 2
    return np.ptp(np.flatnonzero(lit.any(axis=0))), np.ptp(np.flatnonzero(lit.any(axis=1)))


def test_motion_blur_grows_with_the_angular_rate_along_its_axis():
    tier = replace(BARE, exposure_time=0.02)
    dot = np.zeros((SMALL.height, SMALL.width, 3), np.uint8)
    dot[100, 160] = 255
    episode = tier.nominal_episode()
    for rate in (1.0, 2.0):
        # About the camera's y axis the image sweeps sideways by fx·rate·exposure pixels.
        sideways = Motion((0.0, rate, 0.0), (0.0, 0.0, 0.0), math.inf)
        frame = tier.apply(dot, np.random.default_rng(0), episode, SMALL, sideways)
        width, height = _smear(frame)
        assert width == pytest.approx(SMALL.fx * rate * 0.02, abs=1.5) and height <= 1
        upwards = Motion((rate, 0.0, 0.0), (0.0, 0.0, 0.0), math.inf)
        frame = tier.apply(dot, np.random.default_rng(0), episode, SMALL, upwards)
        width, height = _smear(frame)
        assert height == pytest.approx(SMALL.fy * rate * 0.02, abs=1.5) and width <= 1
    # Moving sideways at 2 m/s past a surface 1 m away: the centre's flow, fx·v·t/depth.
    moving = Motion((0.0, 0.0, 0.0), (2.0, 0.0, 0.0), 1.0)
    width, _ = _smear(tier.apply(dot, np.random.default_rng(0), episode, SMALL, moving))
    assert width == pytest.approx(SMALL.fx * 2.0 * 0.02, abs=1.5)
    # In a world: the drone's yaw rate smears its front camera's frame sideways, its pitch
    # rate up and down (detail across the smear drops most).
    ratio = {}
    for axis, name in ((2, "yaw"), (1, "pitch"), (0, "still")):
        world = _world(tier)
        world.vehicles.state[0, 9 + axis] = 0.0 if name == "still" else 1.5  # p, q, r
        across, along = _gradients(world.image(0, "front"))
        ratio[name] = across / along
    assert ratio["yaw"] < 0.75 * ratio["still"] and ratio["pitch"] > 1.3 * ratio["still"]


def test_exposure_scales_the_mean_brightness():
    world = _world()
    clean = world.image(0, "front")
    means = {}
    for exposure in (0.5, 1.0, 1.5):
        tier = replace(BARE, exposure=exposure)
        episode = tier.nominal_episode()
        frame = tier.apply(clean, np.random.default_rng(0), episode, world.cameras["front"])
        means[exposure] = frame.astype(np.float64).mean()
    assert means[1.0] == pytest.approx(clean.mean(), abs=0.6)
    assert means[0.5] == pytest.approx(0.5 * means[1.0], rel=0.02)
    # Brighter, until the sky saturates.
    assert 1.3 * means[1.0] < means[1.5] <= 1.5 * means[1.0] + 0.5


def test_glint_appears_on_water_only():
    tier = replace(BARE, glint_strength=1.0, glint_slope=0.2)
    # The sun where the front camera's level view 15° down mirrors: its glint is in view.
    sun = (math.cos(math.radians(15)), 0.0, math.sin(math.radians(15)))
    brighter = {}
    for texture in ("water-11", "asphalt-12"):
        frames = []
        for strength in (1.0, 0.0):
            world = _world(replace(tier, glint_strength=strength), texture)
            world.tier_episodes[0] = TierEpisode(1.0, 1.0, sun)
            frames.append(world.image(0, "front").astype(int))
        brighter[texture] = frames[0] - frames[1]
    water = brighter["water-11"]
    assert water.min() >= 0 and (water > 30).sum() > 50
    rows = np.flatnonzero((water > 0).any(axis=(1, 2)))
    assert rows.min() > (World(1).cameras["front"].height - 1) / 2  # below the horizon only
    assert not brighter["asphalt-12"].any()
    # The sun overhead, looking down on a deck at sea: glint around the deck, none on it.
    frames = []
    for strength in (1.0, 0.0):
        world = _world(replace(tier, glint_strength=strength), "water-11", "usv-static")
        world.vehicles.state[0, 0:3] = world.pad_pose()[0][0] + [0.0, 0.0, 3.0]
        world.tier_episodes[0] = TierEpisode(1.0, 1.0, (0.0, 0.0, 1.0))
        frames.append(world.image(0, "bottom").astype(int))
    change = frames[0] - frames[1]
    h, w = change.shape[:2]
    assert not change[h // 2 - 5 : h // 2 + 5, w // 2 - 5 : w // 2 + 5].any()  # the deck
    assert change.max() > 30


def test_the_same_seed_gives_the_same_frames_and_a_saved_state_continues_them():
    a, b, c = (_world("real", "water-11", n=2, seed=s) for s in (4, 4, 5))
    for camera in ("bottom", "front"):
        frames_a, frames_b = a.images(np.arange(2), camera), b.images(np.arange(2), camera)
        assert all(np.array_equal(x, y) for x, y in zip(frames_a, frames_b, strict=True))
        assert not np.array_equal(frames_a[0], c.images(np.arange(2), camera)[0])
        assert not np.array_equal(frames_a[0], frames_a[1])  # each drone its own draws
    state = a.get_state()
    following = a.images(np.arange(2), "front")
    c.set_state(state)
    assert all(
        np.array_equal(x, y)
        for x, y in zip(following, c.images(np.arange(2), "front"), strict=True)
    )


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("read_noise", -1.0, "CameraTier.read_noise must be >= 0"),
        ("electrons_per_level", 0.0, "CameraTier.electrons_per_level must be > 0"),
        ("exposure", float("nan"), "CameraTier.exposure must be a finite number"),
        ("defocus_sigma", "soft", "CameraTier.defocus_sigma must be a number"),
        ("exposure_time", -0.01, "CameraTier.exposure_time must be >= 0"),
        ("jpeg_quality", 101, "CameraTier.jpeg_quality must be <= 100"),
        ("jpeg_quality", 0, "CameraTier.jpeg_quality must be >= 1"),
        ("stream_width", 4, "CameraTier.stream_width must be >= 8"),
        ("stream_width", 640.5, "CameraTier.stream_width must be an integer"),
        ("sun_elevation_deg", (80.0, 10.0), "CameraTier.sun_elevation_deg must have low"),
        ("sun_elevation_deg", 45.0, "CameraTier.sun_elevation_deg must be a"),
        ("glint_slope", 0.0, "CameraTier.glint_slope must be > 0"),
    ],
)
def test_bad_parameters_are_refused_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=message.replace("(", r"\(")) as error:
        CameraTier(**{field: value})
    assert "\n" not in str(error.value)


def test_an_unknown_tier_is_refused_naming_camera_tier():
    with pytest.raises(ValueError, match="camera_tier must be one of off, real"):
        WorldConfig(camera_tier="dslr")
    assert WorldConfig(camera_tier="real").camera_tier == CameraTier()
    assert WorldConfig(camera_tier="off").camera_tier is None
