"""Checks of the pbr / environment / tone-mapping reference (tests/contract_pbr.py) itself:
the split-sum LUT against the issue's numbers, a closed form and the glTF Sample Viewer's own
estimator; the white furnace; energy, normalisation and reciprocity of the direct BRDF; the
tone-mapping operators against the issue's numbers; and shaders/include/tonemap.glsl against
the numpy operators on this machine's OpenGL."""

from __future__ import annotations

import math
from pathlib import Path

import contract_pbr as ref
import numpy as np
import pytest
from conftest import require
from contract_lighting import contract_lighting

ROOT = Path(__file__).resolve().parents[1]
TONEMAP_GLSL = ROOT / "shaders" / "include" / "tonemap.glsl"


# ---------------------------------------------------------------------------- split-sum LUT

#: the issue's reference values, (N.V, roughness) -> (A, B); at (1, 1) the issue's 0.3069 is
#: A + B (= 1 - ln 2 = 0.306853); A alone is 0.306819 there and B 0.0000336
ISSUE_LUT = {(0.5, 0.5): (0.8349, 0.0223), (0.1, 1.0): (0.7363, 0.0239)}


@pytest.mark.parametrize(("nv", "r"), list(ISSUE_LUT))
def test_lut_matches_issue_values(nv, r):
    scale, bias = ref.brdf_lut(nv, r)
    a_ref, b_ref = ISSUE_LUT[nv, r]
    assert scale == pytest.approx(a_ref, abs=1e-4)      # 4 decimals given
    assert bias == pytest.approx(b_ref, abs=1e-4)


def test_lut_rough_normal_view_is_one_minus_ln2():
    scale, bias = ref.brdf_lut(1.0, 1.0)
    assert scale + bias == pytest.approx(0.3069, abs=1e-4)
    assert scale + bias == pytest.approx(1 - math.log(2), abs=1e-7)
    assert bias == pytest.approx(3.36e-5, abs=1e-6)


@pytest.mark.parametrize("nv", [0.02, 0.1, 0.3, 0.5, 0.8, 1.0])
def test_lut_roughness_one_closed_form(nv):
    """At roughness 1, D = 1/pi and Vis = 0.5 / (N.L + N.V): A + B = 1 - N.V ln((1 + N.V) / N.V)."""
    scale, bias = ref.brdf_lut(nv, 1.0)
    assert scale + bias == pytest.approx(1 - nv * math.log((1 + nv) / nv), abs=2e-7)


def test_lut_converged_and_vectorised():
    nv = np.array([[0.05, 0.3], [0.7, 1.0]])
    r = np.array([[0.045, 0.25], [0.6, 0.9]])
    scale, bias = ref.brdf_lut(nv, r)
    scale2, bias2 = ref.brdf_lut(nv, r, samples=160)
    assert scale.shape == bias.shape == (2, 2)
    np.testing.assert_allclose(scale, scale2, atol=1e-6)
    np.testing.assert_allclose(bias, bias2, atol=1e-6)
    for i in range(2):
        for j in range(2):
            one = ref.brdf_lut(nv[i, j], r[i, j])
            assert one == pytest.approx((scale[i, j], bias[i, j]), abs=1e-12)
    mirror = ref.brdf_lut(0.6, 0.0)        # a mirror: A + B = 1, B = (1 - N.V)^5
    assert mirror == pytest.approx((1 - 0.4 ** 5, 0.4 ** 5), abs=1e-9)


def _hammersley_lut(nv, roughness, n=4096):
    """The glTF Sample Viewer's LUT() (ibl_filtering.frag), transliterated: GGX importance
    sampling on the Hammersley set, weight 4 Vis V.H N.L / N.H."""
    i = np.arange(n, dtype=np.uint32)
    bits = i.copy()
    bits = (bits << 16) | (bits >> 16)
    bits = ((bits & 0x55555555) << 1) | ((bits & 0xAAAAAAAA) >> 1)
    bits = ((bits & 0x33333333) << 2) | ((bits & 0xCCCCCCCC) >> 2)
    bits = ((bits & 0x0F0F0F0F) << 4) | ((bits & 0xF0F0F0F0) >> 4)
    bits = ((bits & 0x00FF00FF) << 8) | ((bits & 0xFF00FF00) >> 8)
    u, v = i / n, bits.astype(np.float64) * 2.3283064365386963e-10
    a = roughness * roughness
    ct = np.sqrt((1 - u) / (1 + (a * a - 1) * u))
    st = np.sqrt(1 - ct * ct)
    H = np.stack([st * np.cos(2 * np.pi * v), st * np.sin(2 * np.pi * v), ct], -1)
    V = np.array([math.sqrt(1 - nv * nv), 0.0, nv])
    vdh = H @ V
    L = 2 * vdh[:, None] * H - V
    ndl, ndh, vdh = np.clip(L[:, 2], 0, 1), np.clip(H[:, 2], 0, 1), np.clip(vdh, 0, 1)
    a2 = roughness ** 4
    vis = 0.5 / (ndl * np.sqrt(nv * nv * (1 - a2) + a2) + nv * np.sqrt(ndl * ndl * (1 - a2) + a2))
    w = np.where(ndl > 0, vis * vdh * ndl / ndh, 0.0)
    fc = (1 - vdh) ** 5
    return 4 * ((1 - fc) * w).sum() / n, 4 * (fc * w).sum() / n


@pytest.mark.parametrize(("nv", "r"), [(0.5, 0.5), (0.1, 1.0), (0.9, 0.2), (0.25, 0.75)])
def test_lut_agrees_with_sample_viewer_estimator(nv, r):
    assert ref.brdf_lut(nv, r) == pytest.approx(_hammersley_lut(nv, r), abs=2e-3)


# ----------------------------------------------------------------------- direct BRDF sanity

def _hemisphere(n=160):
    """Gauss-Legendre nodes over the upper hemisphere about +Z: directions (n, n, 3) and weights
    of the projected solid angle (cos(theta) dω)."""
    x, w = np.polynomial.legendre.leggauss(n)
    mu, phi = np.meshgrid(0.5 * (x + 1), np.pi * (x + 1), indexing="ij")
    W = np.outer(0.5 * w, np.pi * w) * mu
    s = np.sqrt(1 - mu * mu)
    return np.stack([s * np.cos(phi), s * np.sin(phi), mu], -1), W


def _albedo(nv, r, base, metallic, n=160):
    L, W = _hemisphere(n)
    V = np.array([math.sqrt(1 - nv * nv), 0.0, nv])
    f = ref.brdf_direct(np.array([0.0, 0.0, 1.0]), V, L, base, metallic, r)
    return (f * W[..., None]).sum((0, 1))


@pytest.mark.parametrize("r", [0.045, 0.1, 0.3, 0.6, 1.0])
def test_ggx_D_integrates_to_one_over_projected_solid_angle(r):
    edges = np.concatenate([[0.0], np.geomspace(1e-7, math.pi / 2, 60)])
    x, w = np.polynomial.legendre.leggauss(16)
    lo, hi = edges[:-1, None], edges[1:, None]
    th = lo + (hi - lo) * 0.5 * (x + 1)
    wt = (hi - lo) * 0.5 * w
    total = (ref.ggx_D(np.cos(th), r) * np.cos(th) * np.sin(th) * wt).sum() * 2 * math.pi
    assert total == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("nv", [0.1, 0.3, 0.5, 0.8, 1.0])
def test_white_dielectric_albedo_at_roughness_one_at_most_one(nv):
    assert _albedo(nv, 1.0, [1, 1, 1], 0.0)[0] <= 1.0
    # (Appendix B's mix by the per-light Fresnel is not strictly energy conserving: at grazing
    # views a white dielectric reflects a little more than it receives, e.g. 1.009 at roughness
    # 1 and N.V = 0.02, 1.14 at roughness 0.5 and N.V = 0.02; the reference keeps it, as written.)


@pytest.mark.parametrize(("nv", "r"), [(0.5, 0.5), (0.5, 1.0), (0.9, 0.3), (0.2, 0.7)])
def test_metal_albedo_is_the_lut(nv, r):
    """White metal: f = Vis D, its albedo is A + B; black metal: f = fw Vis D, albedo B. Ties the
    direct BRDF and the LUT quadrature (two different integrations) together."""
    scale, bias = (float(x) for x in ref.brdf_lut(nv, r))
    assert _albedo(nv, r, [1, 1, 1], 1.0) == pytest.approx([scale + bias] * 3, abs=1e-6)
    assert _albedo(nv, r, [0, 0, 0], 1.0) == pytest.approx([bias] * 3, abs=1e-6)
    assert scale + bias <= 1.0


def test_brdf_reciprocity():
    rng = np.random.default_rng(3)

    def upper(n):
        v = rng.normal(size=(n, 3))
        v[:, 2] = np.abs(v[:, 2]) + 0.05
        return v / np.linalg.norm(v, axis=-1, keepdims=True)

    N = np.array([0.0, 0.0, 1.0])
    V, L = upper(500), upper(500)
    base = rng.uniform(0, 1, (500, 3))
    metallic, rough = rng.uniform(0, 1, 500), rng.uniform(0, 1, 500)
    np.testing.assert_allclose(ref.brdf_direct(N, V, L, base, metallic, rough),
                               ref.brdf_direct(N, L, V, base, metallic, rough), rtol=1e-12)


def test_brdf_normal_incidence_closed_form():
    r, base = 0.4, np.array([0.9, 0.5, 0.1])
    a2 = r ** 4
    n = np.array([0.0, 0.0, 1.0])
    spec = 0.25 / (math.pi * a2)          # D = 1 / (pi a^2), Vis = 1/4, fw = 0 at N = V = L
    f = ref.brdf_direct(n, n, n, base, 0.3, r)
    expected = 0.7 * (0.96 * base / math.pi + 0.04 * spec) + 0.3 * base * spec
    assert f == pytest.approx(expected, rel=1e-12)
    # below the horizon: no specular; the diffuse part alone (the light sum multiplies it by 0)
    f_below = ref.brdf_direct(n, n, np.array([0.6, 0.0, -0.8]), base, 0.0, r)
    assert f_below == pytest.approx(base / math.pi * (1 - (0.04 + 0.96 * (1 - math.sqrt(0.1)) ** 5)))


def test_pbr_direct_reads_lights_like_the_lighting_reference():
    """C * att * cone * max(N.L, 0) of every light type as contract_lighting.py reads it
    (diffuse 1, no specular, no light ambient): pbr_direct / f must give the same."""
    P = np.array([[0.3, 0.0, -0.2], [-1.0, 0.5, 0.4], [0.0, -0.3, 1.5], [2.0, 0.1, 0.0]])
    N = ref._normalize(np.array([0.2, 1.0, -0.1]))   # one plane (contract_lighting takes one normal)
    eye = [0.0, 2.0, 5.0]
    lights = [
        {"type": "directional", "direction": [-1, -2, -0.5], "color": [1, 0.5, 0.25], "intensity": 2},
        {"type": "point", "position": [1, 3, 1], "attenuation": {"linear": 0.2, "quadratic": 0.05}},
        {"type": "spot", "position": [0, 4, 0], "direction": [0, -1, 0.1], "inner_cone": 40,
         "outer_cone": 90, "exponent": 2, "intensity": 3},
    ]
    mat = {"base_color": [0.5, 0.6, 0.7], "metallic": 0.2, "roughness": 0.35}
    V = ref._normalize(np.asarray(eye) - P)
    for lt in lights:
        _, L, _ = ref.light_terms(P, lt)
        f = ref.brdf_direct(N, V, L, mat["base_color"], mat["metallic"], mat["roughness"])
        got = ref.pbr_direct(P, N, eye, [lt], mat)
        blinn = contract_lighting(P, N, eye, [lt], {"diffuse": [1, 1, 1]})
        np.testing.assert_allclose(got, blinn * f, rtol=1e-12, atol=1e-15)
    # emissive x strength, unshaded; an ambient light = a uniform environment of its colour
    glow = {**mat, "emissive": [0.5, 1, 2], "emissive_strength": 3}
    assert ref.pbr_direct(P, N, eye, [], glow) == pytest.approx(np.tile([1.5, 3, 6], (4, 1)))
    amb = {"type": "ambient", "color": [0.2, 0.4, 0.6], "intensity": 2}
    np.testing.assert_allclose(ref.pbr_direct(P, N, eye, [amb], mat, occlusion=0.5),
                               0.5 * ref.ibl_uniform(N, V, mat["base_color"], 0.2, 0.35, [0.4, 0.8, 1.2]))
    assert ref.pbr_direct(P, N, eye, [amb], mat, ambient=False) == pytest.approx(np.zeros((4, 3)))
    # defaults: base colour from diffuse, else 0.8
    d = ref.material_params({"diffuse": [0.1, 0.2, 0.3]})
    assert list(d[0]) == [0.1, 0.2, 0.3] and d[1:3] == (0.0, 0.5)
    assert list(ref.material_params({})[0]) == [0.8, 0.8, 0.8]


# ------------------------------------------------------------------- environment: furnace

@pytest.mark.parametrize("metallic", [0.0, 0.5, 1.0])
def test_white_furnace(metallic):
    nv = np.array([1.0, 0.8, 0.5, 0.2, 0.05, 0.0])
    N = np.array([0.0, 0.0, 1.0])
    V = np.stack([np.sqrt(1 - nv * nv), np.zeros_like(nv), nv], -1)
    for r in (0.0, 0.045, 0.25, 0.5, 0.75, 1.0):
        L_env = np.array([0.3, 1.0, 2.5])
        out = ref.ibl_uniform(N, V, [1, 1, 1], metallic, r, L_env, clamp_roughness=False)
        np.testing.assert_allclose(out, np.broadcast_to(L_env, out.shape), rtol=1e-12)


def test_furnace_without_multiple_scattering_darkens_rough_metal():
    N = np.array([0.0, 0.0, 1.0])
    single = ref.ibl_uniform(N, N, [1, 1, 1], 1.0, 1.0, 1.0, ms=False)
    assert single == pytest.approx([1 - math.log(2)] * 3, abs=1e-7)     # = A + B at (1, 1): 0.3069
    V = np.array([math.sqrt(0.75), 0.0, 0.5])
    assert ref.ibl_uniform(N, V, [1, 1, 1], 1.0, 1.0, 1.0, ms=False)[0] == pytest.approx(0.45069, abs=1e-5)
    assert ref.ibl_uniform(N, V, [1, 1, 1], 1.0, 0.5, 1.0, ms=False)[0] == pytest.approx(0.85726, abs=1e-5)
    # a dielectric's mix(diffuse, specular, .) of two equal radiances shows L either way
    assert ref.ibl_uniform(N, V, [1, 1, 1], 0.0, 1.0, 1.0, ms=False) == pytest.approx([1.0] * 3)


def test_ibl_coloured_metal_and_dielectric():
    N = np.array([0.0, 0.0, 1.0])
    V = np.array([0.6, 0.0, 0.8])
    scale, bias = ref.brdf_lut(0.8, 0.3)
    base = np.array([0.9, 0.6, 0.2])
    f0 = base
    k_s = f0 + (np.maximum(0.7, f0) - f0) * 0.2 ** 5
    fss = k_s * scale + bias
    f_avg = f0 + (1 - f0) / 21
    ems = 1 - scale - bias
    g = fss + ems * fss * f_avg / (1 - f_avg * ems)
    # ibl_uniform's LUT uses 32 x 32 nodes, brdf_lut's default 64 x 64: equal to ~1e-8
    assert ref.ibl_uniform(N, V, base, 1.0, 0.3, 2.0) == pytest.approx(2 * g, rel=1e-6)
    assert ref.ibl_uniform(N, V, base, 1.0, 0.3, 2.0, samples=64) == pytest.approx(2 * g, rel=1e-12)
    g_d = ref.ibl_ggx_fresnel(0.8, 0.3, [0.04] * 3, samples=64)
    assert ref.ibl_uniform(N, V, base, 0.0, 0.3, 2.0, samples=64) == pytest.approx(2 * (base * (1 - g_d) + g_d),
                                                                                     rel=1e-12)
    assert np.all(g < 1) and np.all(g_d < 1)


# ---------------------------------------------------------------------------- tone mapping

GREYS = np.array([0.18, 1.0, 4.0])
#: the issue's numbers (grey in; they are the red channel's: ACES's 5-digit output matrix takes
#: grey 1.0 to (0.619115, 0.619115, 0.619109), its blue row summing to 0.99999)
ISSUE_TONEMAP = {
    "pbr_neutral": [0.14, 0.86909, 0.98326],
    "aces": [0.10559, 0.61912, 0.90901],
}
#: what this reference gives for three.js's AgX at greys 0.18, 1, 4 (no published numbers to check
#: against; its 4-digit Rec.2020 matrices keep grey grey to ~1e-4 only)
AGX_GREYS = [[0.2145486, 0.2145024, 0.2144992],
             [0.5902294, 0.5901361, 0.5901023],
             [0.8610164, 0.8609102, 0.8608388]]


@pytest.mark.parametrize("mode", list(ISSUE_TONEMAP))
def test_tonemap_issue_numbers(mode):
    out = ref.TONEMAPS[mode](np.repeat(GREYS[:, None], 3, -1))
    np.testing.assert_allclose(out[:, 0], ISSUE_TONEMAP[mode], atol=5e-6)   # 5 decimals: half a unit
    np.testing.assert_allclose(out, np.repeat(out[:, :1], 3, -1), atol=2e-5)


def test_tonemap_agx_greys():
    out = ref.tonemap_agx(np.repeat(GREYS[:, None], 3, -1))
    np.testing.assert_allclose(out, AGX_GREYS, atol=1e-6)
    assert np.ptp(out, axis=-1).max() < 1e-3          # grey stays (nearly: 4-digit matrices) grey


def test_tonemap_matrices_orientation():
    """Every matrix maps white to white in the orientation used (row sums 1: the columns of the
    GLSL constructors); three.js's outset is the inverse of Filament's AgXOutsetMatrixInv."""
    for M in (ref.ACES_INPUT_MAT, ref.ACES_OUTPUT_MAT, ref.LINEAR_SRGB_TO_LINEAR_REC2020,
              ref.AGX_INSET_MATRIX):
        np.testing.assert_allclose(M.sum(1), 1.0, atol=2e-4)
    np.testing.assert_allclose(ref.LINEAR_REC2020_TO_LINEAR_SRGB.sum(1), 1.0, atol=2e-4)
    outset_inv = np.array([[0.899796955911611, 0.11142098895748, 0.11142098895748],
                           [0.0871996192028351, 0.875575586156966, 0.0871996192028349],
                           [0.013003424885555, 0.0130034248855548, 0.801379391839686]]).T
    np.testing.assert_allclose(ref.AGX_OUTSET_MATRIX @ outset_inv, np.eye(3), atol=1e-12)
    np.testing.assert_allclose(ref.LINEAR_SRGB_TO_LINEAR_REC2020 @ ref.LINEAR_REC2020_TO_LINEAR_SRGB,
                               np.eye(3), atol=3e-4)


@pytest.mark.parametrize("mode", ["pbr_neutral", "aces", "agx"])
def test_tonemap_range_and_monotonic_greys(mode):
    g = np.geomspace(1e-4, 1e4, 400)
    out = ref.TONEMAPS[mode](np.repeat(g[:, None], 3, -1))[:, 1]
    assert np.all(out >= 0) and np.all(out <= 1)
    assert np.all(np.diff(out) >= -1e-12)
    assert ref.TONEMAPS[mode](np.zeros(3)) == pytest.approx(np.zeros(3), abs=1e-3)


def test_pbr_neutral_is_identity_below_compression():
    c = np.array([0.3, 0.5, 0.7])           # min >= 0.08: offset 0.04; peak 0.66 < 0.76
    assert ref.tonemap_pbr_neutral(c) == pytest.approx(c - 0.04)


def test_exposure_and_none():
    c = np.array([[0.1, 0.5, 2.0]])
    assert ref.apply_exposure(c, 1) == pytest.approx(2 * c)
    assert ref.apply_exposure(c, -2) == pytest.approx(c / 4)
    assert ref.tonemap(c, "none") == pytest.approx(np.clip(c, 0, 1))
    assert ref.tonemap(c, "aces", 1.5) == pytest.approx(ref.tonemap_aces_hill(c * 2 ** 1.5))


def test_equirect_uv():
    d = np.array([[0, 0, -1], [1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 2, -2]], float)
    uv = ref.equirect_uv(d)
    np.testing.assert_allclose(uv[:3], [[0.5, 0.5], [0.75, 0.5], [0.25, 0.5]], atol=1e-12)
    np.testing.assert_allclose(uv[3:5, 1], [0.0, 1.0], atol=1e-12)     # the poles (any u)
    assert uv[5, 1] == pytest.approx(0.5) and uv[5, 0] in (pytest.approx(0.0), pytest.approx(1.0))
    assert uv[6] == pytest.approx([0.5, 0.25])


# -------------------------------------------------------- tonemap.glsl on this machine's GL

def _tonemap_inputs() -> np.ndarray:
    levels = [0.0, 1e-3, 0.01, 0.05, 0.18, 0.5, 0.76, 0.8, 1.0, 2.0, 4.0, 16.0, 100.0]
    greys = np.repeat(np.array(levels)[:, None], 3, -1)
    few = [0.0, 0.01, 0.18, 0.5, 1.0, 4.0, 16.0, 100.0]
    grid = np.array(np.meshgrid(few, few, few, indexing="ij")).reshape(3, -1).T
    rng = np.random.default_rng(11)
    rand = 10.0 ** rng.uniform(-3, 2, (300, 3))
    special = np.array([[4.0, 0.5, 0.01], [0.01, 0.5, 4.0], [1.2, 0.9, 0.05], [-0.1, 0.3, 0.2]])
    return np.concatenate([greys, grid, rand, special]).astype(np.float32)


_VERTEX = """#version 330
void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2));
    gl_Position = vec4(p * 2.0 - 1.0, 0.0, 1.0);
}
"""

_FRAGMENT_MAIN = """
uniform sampler2D u_in;
layout(location = 0) out vec4 out_neutral;
layout(location = 1) out vec4 out_aces;
layout(location = 2) out vec4 out_agx;
void main() {
    vec3 c = texelFetch(u_in, ivec2(gl_FragCoord.xy), 0).rgb;
    out_neutral = vec4(tonemap_pbr_neutral(c), 1.0);
    out_aces = vec4(tonemap_aces(c), 1.0);
    out_agx = vec4(tonemap_agx(c), 1.0);
}
"""


def _run_tonemap_glsl(c: np.ndarray) -> np.ndarray:
    """tonemap.glsl's three operators in a GLSL 330 fragment shader (a full-screen triangle
    over an N x 1 float32 target, inputs from a float32 texture): (N, 3 operators, RGB)."""
    try:
        import moderngl
        ctx = moderngl.create_standalone_context(backend="egl", require=330)
    except Exception as exc:  # no EGL / OpenGL here
        require(False, f"no OpenGL 3.3 context through EGL: {exc}")
    try:
        n = c.shape[0]
        prog = ctx.program(vertex_shader=_VERTEX,
                           fragment_shader="#version 330\n" + TONEMAP_GLSL.read_text(encoding="utf-8")
                           + _FRAGMENT_MAIN)
        src = ctx.texture((n, 1), 3, c.astype(np.float32).tobytes(), dtype="f4")
        src.filter = (moderngl.NEAREST, moderngl.NEAREST)
        targets = [ctx.texture((n, 1), 4, dtype="f4") for _ in range(3)]
        fbo = ctx.framebuffer(color_attachments=targets)
        fbo.use()
        fbo.viewport = (0, 0, n, 1)
        src.use(0)
        prog["u_in"].value = 0
        ctx.vertex_array(prog, []).render(moderngl.TRIANGLES, vertices=3)
        out = [np.frombuffer(t.read(), np.float32).reshape(n, 4)[:, :3] for t in targets]
        assert ctx.error == "GL_NO_ERROR"
    finally:
        ctx.release()
    return np.stack(out, 1).astype(np.float64)


@pytest.mark.gpu
def test_tonemap_glsl_matches_numpy():
    c = _tonemap_inputs()
    got = _run_tonemap_glsl(c)
    c64 = c.astype(np.float64)
    for k, fn in enumerate((ref.tonemap_pbr_neutral, ref.tonemap_aces_hill, ref.tonemap_agx)):
        want = fn(c64)
        # 1e-5 relative to the colour's brightest channel (at least 0.01): a dim channel of a bright
        # colour carries the float32 rounding of the matrices' bright terms
        scale = np.maximum(np.abs(want).max(-1, keepdims=True), 1e-2)
        bad = (np.abs(got[:, k] - want) > 1e-5 * scale).any(-1)
        assert not bad.any(), (fn.__name__, c[bad][:5], got[bad, k][:5], want[bad][:5])
