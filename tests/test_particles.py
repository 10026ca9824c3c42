"""Particles (CONTRACT.md, "Particles"): the closed-form state against formulas written out here
(emission times, motion, bounds, counts, life curves), presets and overrides, determinism and
seeking, and rendered pixels against the contract's blending and fog formulas in linear output
(depth against opaque walls, compositing with transparent surfaces, the default sprite and an
image sprite). Hostile values exit 2 at their line."""

from __future__ import annotations

import hashlib
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import yaml
from PIL import Image

from ggl_cli.errors import SceneError
from ggl_cli.particles import simulate
from ggl_cli.particles.emitter import reach, resolve
from ggl_cli.particles.presets import DEFAULTS, PRESETS, preset_table
from ggl_cli.pipeline import Renderer
from ggl_cli.schema import models as m
from ggl_cli.schema.validate import parse_scene_file

ROOT = Path(__file__).resolve().parents[1]


def emitter(**keys):
    return resolve(m.Particles.model_validate(keys), 0)


def times(e, n: int = 23) -> np.ndarray:
    """System times from before the first birth to three periods on."""
    return np.linspace(0.0, 3.0 * e.period, n)


# -- emission: counts and times ---------------------------------------------------------------

@pytest.mark.parametrize("rate_factor", [0.3, 1.0, 2.5])
def test_at_most_count_alive(rate_factor):
    e = emitter(count=500, lifetime=2.0, rate=rate_factor * 500 / 2.0, seed=1)
    counts = [len(simulate.alive(e, tau)[0]) for tau in times(e, 61)]
    assert max(counts) <= 500
    if rate_factor >= 1.0:                       # fills up, then stays full or waits for deaths
        assert max(counts) == 500
    else:                                        # births 1 / rate apart live `lifetime`
        assert abs(counts[-1] - e.rate * e.lifetime) <= 1


def test_default_rate_is_steady_after_one_lifetime():
    e = emitter(count=300, lifetime=1.5)
    assert e.rate == pytest.approx(300 / 1.5)
    for tau in np.linspace(1.5, 7.0, 12):
        assert len(simulate.alive(e, tau)[0]) == 300


@pytest.mark.parametrize("preset", sorted(PRESETS))
def test_presets_start_in_their_steady_state(preset):
    e = emitter(preset=preset, count=400)
    assert len(simulate.instance_data(e, 0.0)) == 400


def test_births_follow_the_rate_and_heights_the_speed():
    """Point emitter, straight up at speed s: a particle's height is s * age, and the ages
    are the slots' times since birth, ``(tau - i / rate) mod lifetime`` (default rate)."""
    s, life, n = 2.0, 1.2, 50
    e = emitter(count=n, lifetime=life, speed=s, spread=0, position=[1, 2, 3])
    for tau in (0.3, 1.1, 4.9):
        rows = simulate.instance_data(replace_prewarm(e, tau), 0.0)
        slots = np.arange(n) / (n / life)
        since = tau - slots
        ages = np.sort(np.mod(since[since >= 0], life))
        heights = np.sort(rows[:, 1] - 2.0)
        np.testing.assert_allclose(heights, s * ages, atol=2e-5)
        np.testing.assert_allclose(rows[:, [0, 2]], np.broadcast_to([1.0, 3.0], (len(rows), 2)), atol=1e-6)


def replace_prewarm(e, prewarm: float):
    from dataclasses import replace
    return replace(e, prewarm=prewarm)


def test_scene_time_adds_to_prewarm():
    e = emitter(preset="vortex", count=200, seed=4)
    a = simulate.instance_data(e, 0.75)
    b = simulate.instance_data(replace_prewarm(e, e.prewarm + 0.75), 0.0)
    assert a.tobytes() == b.tobytes()


# -- motion --------------------------------------------------------------------------------------

def test_gravity_makes_a_parabola():
    s, g = 3.0, 9.8
    e = emitter(count=200, lifetime=0.6, speed=s, spread=0, gravity=g, prewarm=5.0)
    _, age = simulate.alive(e, e.prewarm)
    rows = simulate.instance_data(e, 0.0)
    np.testing.assert_allclose(rows[:, 1], s * age - 0.5 * g * age ** 2, atol=2e-5)
    assert rows[:, 1].max() <= s * s / (2 * g) + 1e-5


def test_gravity_vector():
    e = emitter(count=50, lifetime=1.0, speed=0, gravity=[2.0, 0.0, -4.0], prewarm=3.0)
    _, age = simulate.alive(e, e.prewarm)
    rows = simulate.instance_data(e, 0.0)
    np.testing.assert_allclose(rows[:, 0], 0.5 * 2.0 * age ** 2, atol=1e-5)
    np.testing.assert_allclose(rows[:, 2], 0.5 * -4.0 * age ** 2, atol=1e-5)


def test_spread_is_a_cone_about_the_direction():
    d = np.array([1.0, 1.0, 0.0]) / math.sqrt(2)
    e = emitter(count=4000, lifetime=1.0, speed=1.0, spread=20, direction=[1, 1, 0], prewarm=2.0, seed=9)
    rows = simulate.instance_data(e, 0.0)
    v = rows[:, :3].astype(np.float64)
    lengths = np.linalg.norm(v, axis=1)
    keep = lengths > 1e-3
    angles = np.degrees(np.arccos(np.clip(v[keep] @ d / lengths[keep], -1, 1)))
    assert angles.max() <= 20.0 + 0.05
    assert angles.max() > 19.0                   # the cone is filled to its edge
    assert angles.min() < 2.0


def test_ring_arms_turn_with_swirl():
    """Ring of radius r with 4 arms, straight up, turning w degrees per second: particle k
    stays at distance r from the axis at angle 2 pi k / 4 + w * age (right-handed about +Y:
    (r cos phi, -, -r sin phi))."""
    r, w = 1.5, 70.0
    e = emitter(count=64, lifetime=2.0, speed=0.5, spread=0, swirl=w, prewarm=3.3,
                shape={"type": "ring", "radius": r, "arms": 4})
    ids, age = simulate.alive(e, e.prewarm)
    rows = simulate.instance_data(e, 0.0)
    x, z = rows[:, 0].astype(np.float64), rows[:, 2].astype(np.float64)
    np.testing.assert_allclose(np.hypot(x, z), r, atol=1e-5)
    phi = 2 * math.pi * (ids % 4) / 4 + math.radians(w) * age
    diff = np.angle(np.exp(1j * (np.arctan2(-z, x) - phi)))
    np.testing.assert_allclose(diff, 0.0, atol=1e-4)
    np.testing.assert_allclose(rows[:, 1], 0.5 * age, atol=1e-5)


@pytest.mark.parametrize("shape", [{"type": "box", "size": [2.0, 0.5, 1.0]}, {"type": "sphere", "radius": 0.8}])
def test_shapes_hold_their_start_points(shape):
    e = emitter(count=3000, speed=0, shape=shape, position=[0, 1, 0], prewarm=2.0, seed=5)
    p = simulate.instance_data(e, 0.0)[:, :3].astype(np.float64) - [0, 1, 0]
    if shape["type"] == "box":
        half = np.array(shape["size"]) / 2
        assert np.all(np.abs(p) <= half + 1e-6)
        assert np.all(np.abs(p).max(axis=0) > 0.97 * half)
    else:
        radius = np.linalg.norm(p, axis=1)
        assert radius.max() <= 0.8 + 1e-6
        assert radius.max() > 0.78
        assert abs(np.mean(radius ** 3) / 0.8 ** 3 - 0.5) < 0.05     # uniform in the ball


def test_jitter_is_sideways_and_bounded():
    e = emitter(count=2000, speed=0, jitter=0.3, jitter_frequency=0.7, lifetime=3.0, prewarm=4.0, seed=2)
    rows = simulate.instance_data(e, 0.0)
    assert np.all(rows[:, 1] == 0.0)
    assert np.abs(rows[:, [0, 2]]).max() <= 2 * 0.3 + 1e-6
    assert np.abs(rows[:, [0, 2]]).max() > 0.5


def bound(keys: dict) -> float:
    """The farthest a particle centre can get from ``position``, from the emitter values:
    written out here, not read from ggl_cli.particles.emitter.reach."""
    v = {**DEFAULTS, **PRESETS.get(keys.get("preset", ""), {}), **keys}
    shape = v["shape"]
    extent = {"point": 0.0, "box": 0.5 * float(np.linalg.norm(shape.get("size", [1, 1, 1]))),
              "sphere": shape.get("radius", 0.5), "ring": shape.get("radius", 1.0)}[shape["type"]]
    speed = v["speed"] if np.isscalar(v["speed"]) else max(v["speed"])
    g = v["gravity"]
    g = abs(g) if np.isscalar(g) else float(np.linalg.norm(g))
    life = v["lifetime"]
    return extent + speed * life + 0.5 * g * life ** 2 + 2 * math.sqrt(2) * v["jitter"]


BOUND_CASES = {
    "vortex": {"preset": "vortex"},
    "fireflies": {"preset": "fireflies"},
    "fountain": {"speed": [1.0, 3.0], "spread": 60, "gravity": 9.8, "lifetime": 0.8},
    "everything": {"speed": 2.0, "spread": 180, "gravity": [0, -1, 2], "swirl": 200, "jitter": 0.4,
                   "shape": {"type": "sphere", "radius": 0.5}, "lifetime": 1.5},
}


@pytest.mark.parametrize("name", sorted(BOUND_CASES))
def test_particles_stay_inside_the_reachable_volume(name):
    keys = {**BOUND_CASES[name], "count": 3000, "seed": 13, "position": [2.0, 0.5, -1.0]}
    e = emitter(**keys)
    limit = bound(keys)
    assert reach(e) == pytest.approx(limit)
    worst = 0.0
    for t in np.linspace(0.0, 2 * e.period, 9):
        rows = simulate.instance_data(e, float(t))
        assert len(rows) <= 3000
        dist = np.linalg.norm(rows[:, :3].astype(np.float64) - [2.0, 0.5, -1.0], axis=1)
        worst = max(worst, float(dist.max()) if len(dist) else 0.0)
    assert worst <= limit * (1 + 1e-5) + 1e-5
    assert worst > 0.4 * limit                  # the bound is not absurdly loose


def test_life_curves_of_size_colour_and_alpha():
    e = emitter(count=400, lifetime=2.0, size=0.2, size_end=0.6, color=[1.0, 0.5, 0.0],
                color_end=[0.0, 0.5, 1.0], opacity=0.8, fade_in=0.25, fade_out=0.5, prewarm=3.0)
    _, age = simulate.alive(e, e.prewarm)
    rows = simulate.instance_data(e, 0.0)
    x = age / 2.0
    np.testing.assert_allclose(rows[:, 3], 0.2 + 0.4 * x, atol=1e-6)
    np.testing.assert_allclose(rows[:, 4:7], np.outer(1 - x, [1.0, 0.5, 0.0]) + np.outer(x, [0.0, 0.5, 1.0]),
                               atol=1e-6)
    ramp = np.minimum(np.clip(x / 0.25, 0, 1), 1.0) * np.clip((1 - x) / 0.5, 0, 1)
    np.testing.assert_allclose(rows[:, 7], 0.8 * ramp, atol=1e-6)


# -- presets and overrides ---------------------------------------------------------------------

def test_presets_are_their_values():
    for name, values in PRESETS.items():
        e = emitter(preset=name)
        assert e.lifetime == values["lifetime"] and e.blend == values["blend"]
        assert e.speed == tuple(values["speed"])
        assert e.color == tuple(values["color"])


def test_a_preset_key_is_overridden_alone():
    base = emitter(preset="fireflies", count=100, seed=3)
    red = emitter(preset="fireflies", count=100, seed=3, color=[1, 0, 0])
    assert red.color == (1.0, 0.0, 0.0)
    assert red.color_end == base.color_end and red.size == base.size and red.shape == base.shape
    a, b = simulate.instance_data(base, 0.0), simulate.instance_data(red, 0.0)
    np.testing.assert_array_equal(a[:, :4], b[:, :4])         # same particles, only the colour differs
    assert not np.array_equal(a[:, 4:7], b[:, 4:7])


def test_shape_by_name_takes_its_defaults():
    assert emitter(shape="sphere").radius == 0.5
    assert emitter(shape="ring").radius == 1.0


def test_readme_lists_the_preset_values():
    readme = (ROOT / "docs" / "particles.md").read_text(encoding="utf-8")
    assert preset_table() in readme, "docs/particles.md's particle table is stale: paste presets.preset_table()"


# -- determinism -------------------------------------------------------------------------------

def test_same_seed_same_state_other_seed_other_state():
    a = simulate.instance_data(emitter(preset="vortex", seed=7), 0.3)
    b = simulate.instance_data(emitter(preset="vortex", seed=7), 0.3)
    c = simulate.instance_data(emitter(preset="vortex", seed=8), 0.3)
    assert a.tobytes() == b.tobytes()
    assert a.shape == c.shape and not np.array_equal(a, c)


def test_state_is_the_same_in_another_process():
    code = ("import hashlib; from ggl_cli.particles import simulate; from ggl_cli.particles.emitter import resolve;"
            "from ggl_cli.schema import models as m;"
            "e = resolve(m.Particles(preset='fireflies', count=5000, seed=21), 0);"
            "print(hashlib.sha256(simulate.instance_data(e, 1.25).tobytes()).hexdigest())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True, cwd=ROOT)
    here = hashlib.sha256(simulate.instance_data(emitter(preset="fireflies", count=5000, seed=21), 1.25)
                          .tobytes()).hexdigest()
    assert out.stdout.strip() == here


def test_huge_systems_are_computed_in_chunks(monkeypatch):
    e = emitter(preset="fireflies", count=1000, seed=5)
    whole = simulate.instance_data(e, 0.4)
    monkeypatch.setattr(simulate, "CHUNK", 128)
    assert simulate.instance_data(e, 0.4).tobytes() == whole.tobytes()


# -- rendering: pixels against the contract's formulas ----------------------------------------

N = 65                       # odd: the centre pixel is the quad's centre
FOV = 40.0


def px_per_unit(distance: float) -> float:
    return (N / 2) / (distance * math.tan(math.radians(FOV) / 2))


def one_particle(distance: float, color, *, size: float = 1.0, opacity: float = 1.0, blend: str = "alpha",
                 **more) -> dict:
    """A particle that does not move, alive at t = 0, ``distance`` in front of the camera."""
    return {"count": 1, "seed": 0, "position": [0, 0, -distance], "speed": 0, "lifetime": 100.0,
            "prewarm": 1.0, "size": size, "color": [float(c) for c in color], "opacity": opacity, "blend": blend,
            **more}


def scene(particles: list, objects=(), fog=None, materials=None, background=(0, 0, 0)) -> dict:
    out = {"ggl": 1,
           "output": {"width": N, "height": N, "samples": 1, "color_space": "linear",
                      "background": list(background)},
           "camera": {"position": [0, 0, 0], "target": [0, 0, -1], "fov": FOV},
           "lights": [{"type": "ambient", "color": [1, 1, 1]}],
           "materials": materials or {},
           "objects": list(objects),
           "particles": particles}
    if fog:
        out["fog"] = fog
    return out


def centre(pixels: np.ndarray) -> np.ndarray:
    return pixels[N // 2, N // 2].astype(np.float64)


def lin(v) -> np.ndarray:
    return np.round(np.clip(np.asarray(v, np.float64), 0, 1) * 255)


def test_alpha_particle_blends_over_the_background(render_dict):
    C, bg = (0.9, 0.4, 0.1), (0.1, 0.2, 0.6)
    px = render_dict(scene([one_particle(6.0, C, opacity=0.6)], background=bg))
    assert np.abs(centre(px) - lin(0.6 * np.array(C) + 0.4 * np.array(bg))).max() <= 1
    assert np.array_equal(px[0, 0], lin(bg))               # the corner is background


def test_additive_particles_add_up(render_dict):
    C, bg = (0.3, 0.2, 0.1), (0.1, 0.1, 0.1)
    two = one_particle(6.0, C, opacity=0.5, blend="additive") | {"count": 2, "rate": 1.0, "prewarm": 5.0}
    px = render_dict(scene([two], background=bg))
    assert np.abs(centre(px) - lin(np.array(bg) + 2 * 0.5 * np.array(C))).max() <= 1


def test_default_sprite_is_a_soft_round_dot(render_dict):
    """Alpha (1 - r^2)^2 at r half-sizes from the centre; nothing at r >= 1."""
    D, S = 5.0, 2.0
    px = render_dict(scene([one_particle(D, (1, 1, 1), size=S)]))
    half = px_per_unit(D) * S / 2                          # pixels from the centre to the edge
    for k in (0, 4, 8, 12, 16):
        r = k / half
        expect = 255 * max(0.0, 1 - r * r) ** 2
        assert abs(float(px[N // 2, N // 2 + k, 0]) - expect) <= 1.5, (k, r)
    k = math.ceil(half) + 1
    assert px[N // 2, N // 2 + k].max() == 0 and px[N // 2 + k, N // 2].max() == 0
    # the quad faces the camera: the dot is round (as wide as it is tall)
    assert np.array_equal(px[N // 2, :, 0], px[:, N // 2, 0])


def test_sprite_image_multiplies_colour_and_alpha(render_dict, tmp_path):
    sprite = tmp_path / "sprite.png"
    Image.new("RGBA", (8, 8), (255, 128, 0, 102)).save(sprite)   # alpha 0.4, sRGB 128 = 0.2158 linear
    g = ((128 / 255 + 0.055) / 1.055) ** 2.4
    C, bg = (0.5, 1.0, 1.0), (0.0, 0.0, 0.4)
    px = render_dict(scene([one_particle(5.0, C, texture=str(sprite))], background=bg))
    a = 102 / 255
    expect = a * np.array(C) * [1.0, g, 0.0] + (1 - a) * np.array(bg)
    assert np.abs(centre(px) - lin(expect)).max() <= 1


@pytest.mark.parametrize("blend", ["alpha", "additive"])
def test_particles_are_fogged(render_dict, blend):
    """Linear fog, visibility f at the particle's distance: alpha systems show f * C + (1 - f) *
    fog colour (CONTRACT.md "Fog"); additive ones add f * C to what is behind."""
    C, F = (0.9, 0.6, 0.2), (0.2, 0.3, 0.5)
    fog = {"mode": "linear", "start": 2.0, "end": 12.0, "color": list(F)}
    for d in (3.0, 7.0, 10.5):
        px = render_dict(scene([one_particle(d, C, size=0.5, blend=blend)], fog=fog))
        f = (12.0 - d) / (12.0 - 2.0)
        expect = f * np.array(C) + ((1 - f) * np.array(F) if blend == "alpha" else 0.0)
        assert np.abs(centre(px) - lin(expect)).max() <= 1, (d, centre(px), lin(expect))


WALL = {"m": {"diffuse": [0.2, 0.7, 0.3]}}


@pytest.mark.parametrize("blend", ["alpha", "additive"])
def test_opaque_walls_hide_particles_behind_them(render_dict, blend):
    wall = {"name": "wall", "mesh": "quad", "material": "m", "shading": "unlit", "position": [0, 0, -5], "scale": 4}
    C = (1.0, 0.2, 0.9)
    behind = render_dict(scene([one_particle(8.0, C, blend=blend)], [wall], materials=WALL))
    in_front = render_dict(scene([one_particle(3.0, C, size=0.4, blend=blend)], [wall], materials=WALL))
    assert np.array_equal(centre(behind), lin([0.2, 0.7, 0.3]))
    expect = C if blend == "alpha" else np.clip(np.array(C) + [0.2, 0.7, 0.3], 0, 1)
    assert np.abs(centre(in_front) - lin(expect)).max() <= 1


def test_particles_write_no_depth(render_dict):
    """An opaque wall is drawn before particles, so no depth write shows with it; a
    transparent surface behind a particle is drawn first (far to near) and a second,
    farther particle system must still show through the nearer one."""
    near = one_particle(4.0, (1.0, 0.0, 0.0), size=0.3, opacity=0.5)
    far = one_particle(8.0, (0.0, 0.0, 1.0), size=2.0, opacity=1.0)
    px = render_dict(scene([near, far]))
    expect = 0.5 * np.array([1.0, 0.0, 0.0]) + 0.5 * np.array([0.0, 0.0, 1.0])
    assert np.abs(centre(px) - lin(expect)).max() <= 1


@pytest.mark.parametrize("particle_distance", [3.0, 8.0])
def test_particles_composite_with_transparent_surfaces(render_dict, particle_distance):
    """A half-transparent pane at distance 5 and a half-transparent particle in front of or
    behind it: whichever is nearer is blended last (``out = a * C + (1 - a) * behind``)."""
    Q, C = np.array([0.2, 0.8, 0.2]), np.array([0.9, 0.1, 0.6])
    pane = {"name": "pane", "mesh": "quad", "material": "glass", "shading": "unlit", "position": [0, 0, -5], "scale": 4}
    mats = {"glass": {"diffuse": Q.tolist(), "opacity": 0.5}}
    px = render_dict(scene([one_particle(particle_distance, C, size=0.6, opacity=0.5)], [pane], materials=mats))
    if particle_distance > 5:
        expect = 0.5 * Q + 0.5 * (0.5 * C)
    else:
        expect = 0.5 * C + 0.5 * (0.5 * Q)
    assert np.abs(centre(px) - lin(expect)).max() <= 1


def test_alpha_particles_are_sorted_far_to_near(render_dict):
    """Two particles on the view axis from a 2-arm ring seen from +X: particle 0 (arm 0, at
    +X, near) and particle 1 (arm 1, at -X, far) with different ages and so colours. In slot
    order the far one would be drawn last; sorted, the near one is on top."""
    keys = {"count": 2, "lifetime": 2.0, "speed": 0, "shape": {"type": "ring", "radius": 1.0, "arms": 2},
            "prewarm": 1.5, "color": [1, 0, 0], "color_end": [0, 0, 1], "opacity": 0.5, "size": 0.5}
    sc = scene([keys])
    sc["camera"] = {"position": [5, 0, 0], "target": [0, 0, 0], "fov": FOV}
    px = render_dict(sc)
    near = np.array([0.25, 0.0, 0.75])           # slot 0: age 1.5 of 2
    far = np.array([0.75, 0.0, 0.25])            # slot 1: age 0.5 of 2
    expect = 0.5 * near + 0.5 * (0.5 * far)
    assert np.abs(centre(px) - lin(expect)).max() <= 1


def test_systems_out_of_view_are_culled(renderer, tmp_path):
    sc = scene([one_particle(5.0, (1, 1, 1)) | {"name": "seen"},
                one_particle(-5.0, (1, 1, 1)) | {"name": "behind_camera"}])
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(sc))
    r = renderer.render(path)
    assert [c.name for c in r.renderlist.culled] == ["behind_camera"]
    assert r.renderlist.drawn_names() == {"seen"}


def test_steady_state_draws_count_particles(renderer, tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text(yaml.safe_dump(scene([{"preset": "vortex", "count": 777, "position": [0, -1, -6]}])))
    r = renderer.render(path)
    assert r.stats.instances == 777 and r.stats.triangles == 2 * 777


# -- determinism and seeking through the renderer ---------------------------------------------

def vortex_scene(tmp_path: Path, seed: int = 7) -> Path:
    path = tmp_path / f"vortex_{seed}.yaml"
    path.write_text(yaml.safe_dump({
        "ggl": 1, "output": {"width": 96, "height": 72},
        "camera": {"position": [0, 2, 6], "target": [0, 1.5, 0]},
        "particles": [{"preset": "vortex", "count": 1500, "seed": seed},
                      {"preset": "fireflies", "count": 100, "seed": seed, "blend": "alpha"}]}))
    return path


def test_frame_n_alone_equals_frame_n_of_a_sequence(tmp_path):
    path = vortex_scene(tmp_path)
    with Renderer() as r:
        frames = [r.render(path, frame=i).pixels for i in range(0, 31, 5)]
    with Renderer() as alone:
        last = alone.render(path, frame=30).pixels
    assert np.array_equal(frames[-1], last)
    assert not np.array_equal(frames[0], frames[-1])          # the system does move


def test_same_scene_same_bytes_in_two_processes_other_seed_other_image(tmp_path):
    path, other = vortex_scene(tmp_path, 7), vortex_scene(tmp_path, 8)
    outs = []
    for i, p in enumerate((path, path, other)):
        out = tmp_path / f"out{i}.png"
        subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", str(p), "-o", str(out)],
                       check=True, capture_output=True, cwd=tmp_path)
        outs.append(np.asarray(Image.open(out)))
    assert np.array_equal(outs[0], outs[1])
    assert not np.array_equal(outs[0], outs[2])


# -- hostile values ----------------------------------------------------------------------------

BAD = {
    "negative_count": ("count: -5", "greater than or equal to 1"),
    "zero_count": ("count: 0", "greater than or equal to 1"),
    "count_over_limit": ("count: 20000000", "less than or equal to 10000000"),
    "lifetime_zero": ("lifetime: 0", "greater than 0"),
    "unknown_preset": ("preset: vortx", "did you mean 'vortex'"),
    "unknown_key": ("colour: [1, 0, 0]", "did you mean 'color'"),
    "speed_range_reversed": ("speed: [2, 1]", "must not be greater than max"),
    "unknown_shape": ("shape: {type: cube}", "unknown emitter shape type 'cube': expected one of point, box"),
    "bad_gravity": ("gravity: fast", "a number (pulls down along -Y)"),
    "bad_prewarm": ("prewarm: warm", "'steady'"),
    "negative_size": ("size: -1", "greater than or equal to 0"),
    "spread_over_180": ("spread: 190", "less than or equal to 180"),
    "opacity_over_1": ("opacity: 2", "less than or equal to 1"),
    "bad_blend": ("blend: add", "'additive' or 'alpha'"),
    "missing_texture": ("texture: nothere.png", "texture file not found"),
    "texture_not_an_image": ("texture: bad.png", "bad.png: unknown image format"),
    "texture_corrupt_png": ("texture: corrupt.png", "corrupt.png"),
}


def bad_scene(tmp_path: Path, line: str) -> Path:
    (tmp_path / "bad.png").write_text("hello, not an image")
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"\0" * 40)
    path = tmp_path / "bad.yaml"
    path.write_text("ggl: 1\ncamera: {position: [0, 2, 6]}\nparticles:\n  - name: p\n"
                    "    preset: fireflies\n    seed: 1\n" + ("    " + line + "\n"))
    return path


@pytest.mark.parametrize("name", sorted(BAD))
def test_bad_values_exit_2_at_their_line(tmp_path, name):
    line, needle = BAD[name]
    if line.startswith("preset"):                 # replaces the preset line
        path = bad_scene(tmp_path, "seed: 2")
        path.write_text(path.read_text().replace("preset: fireflies", line).replace("    seed: 2\n", ""))
        lineno = 5
    else:
        path = bad_scene(tmp_path, line)
        lineno = 7
    out = tmp_path / "out.png"
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "render", str(path), "-o", str(out)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f"{path}:{lineno}:" in proc.stderr, proc.stderr
    assert needle in proc.stderr, proc.stderr
    assert not out.exists()


def test_duplicate_names_and_total_count(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("ggl: 1\ncamera: {position: [0, 2, 6]}\nobjects:\n  - {name: a, mesh: cube}\n"
                    "particles:\n  - {name: a, count: 6000000}\n  - {name: b, count: 6000000}\n")
    with pytest.raises(SceneError) as err:
        parse_scene_file(path)
    text = str(err.value)
    assert f"{path}:6:" in text and "duplicate name 'a'" in text
    assert f"{path}:5:" in text and "too many particles" in text


def test_check_decodes_the_sprite_without_a_gpu(tmp_path):
    path = bad_scene(tmp_path, "texture: bad.png")
    proc = subprocess.run([sys.executable, "-m", "ggl_cli.cli.main", "check", str(path)],
                          capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert proc.returncode == 2 and f"{path}:7:" in proc.stderr and "particles[0].texture" in proc.stderr
