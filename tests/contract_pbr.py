"""The contract's physically based shading, environment light and tone mapping (CONTRACT.md,
"Physically based shading, environment light, tone mapping") written out in numpy,
independently of ggl_cli and of any GPU code: the reference the pbr, environment and
tone-mapping tests compare renders with.

- :func:`brdf_direct` / :func:`pbr_direct`: the glTF 2.0 Appendix B BRDF and the sum over
  punctual lights (lights and materials as written in a scene, read as in
  ``contract_lighting.py``).
- :func:`brdf_lut`: the split-sum scale A and bias B on F0, by a deterministic quadrature
  (Gauss-Legendre over the GGX half-vector distribution, split where N.L reaches 0), the
  integral the Khronos glTF Sample Viewer's ``ibl_filtering.frag`` ``LUT()`` estimates:
  ``A = ∫ (1 - Fc) Vis D N.L dω_L``, ``B = ∫ Fc Vis D N.L dω_L``, ``Fc = (1 - V.H)^5``,
  Vis the height-correlated Smith term, alpha = roughness^2.
- :func:`ibl_uniform`: what a surface shows under a uniform environment (split sum with the
  Fdez-Aguera multiple-scattering term, as the Sample Viewer's ``getIBLGGXFresnel``).
- :func:`tonemap_pbr_neutral`, :func:`tonemap_aces_hill`, :func:`tonemap_agx`,
  :func:`apply_exposure`; :func:`equirect_uv`.

Matrices here are ordinary row-major numpy matrices acting on column vectors (``M @ c``);
the GLSL sources they come from write them column-major (see ``shaders/include/tonemap.glsl``).
"""

from __future__ import annotations

import math

import numpy as np
from contract_lighting import light_geometry

ROUGHNESS_MIN = 0.045   # the contract clamps roughness to [0.045, 1]
NDOTV_MIN = 1e-4        # ... and N.V to at least 1e-4
F0_DIELECTRIC = 0.04


def _dot(a, b):
    return (np.asarray(a) * np.asarray(b)).sum(-1)


def _normalize(v):
    v = np.asarray(v, np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _scalar_field(x):
    """A per-point scalar (metallic, roughness) as an array that broadcasts against (...,)."""
    return np.asarray(x, np.float64)


# --------------------------------------------------------------------------------------------
# Direct light: glTF 2.0 Appendix B
# --------------------------------------------------------------------------------------------

def ggx_D(n_dot_h, roughness) -> np.ndarray:
    """The GGX / Trowbridge-Reitz distribution ``a^2 / (pi ((N.H)^2 (a^2 - 1) + 1)^2)``,
    a = roughness^2 (roughness clamped to [0.045, 1])."""
    r = np.clip(np.asarray(roughness, np.float64), ROUGHNESS_MIN, 1.0)
    a2 = r ** 4
    ndh = np.asarray(n_dot_h, np.float64)
    return a2 / (math.pi * (ndh * ndh * (a2 - 1.0) + 1.0) ** 2)


def smith_vis(n_dot_l, n_dot_v, roughness) -> np.ndarray:
    """The height-correlated Smith visibility
    ``0.5 / (N.L sqrt((N.V)^2 (1 - a^2) + a^2) + N.V sqrt((N.L)^2 (1 - a^2) + a^2))``
    (roughness clamped to [0.045, 1]; no clamping of the dot products here)."""
    r = np.clip(np.asarray(roughness, np.float64), ROUGHNESS_MIN, 1.0)
    a2 = r ** 4
    nl = np.asarray(n_dot_l, np.float64)
    nv = np.asarray(n_dot_v, np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        return 0.5 / (nl * np.sqrt(nv * nv * (1.0 - a2) + a2) + nv * np.sqrt(nl * nl * (1.0 - a2) + a2))


def brdf_direct(N, V, L, base, metallic, roughness) -> np.ndarray:
    """The contract's BRDF f (glTF 2.0 Appendix B) for unit vectors N, V, L (..., 3), linear
    base colour (..., 3), metallic and (perceptual) roughness broadcastable to (...). Returns
    f (..., 3) (not multiplied by N.L). The specular lobe is 0 where N.L <= 0; the diffuse
    part base/pi is returned there too (the light sum multiplies it by max(N.L, 0) = 0)."""
    N, V, L = (np.asarray(x, np.float64) for x in (N, V, L))
    base = np.asarray(base, np.float64)
    metallic = _scalar_field(metallic)[..., None]
    H = _normalize(L + V)
    ndl = _dot(N, L)
    ndv = np.maximum(_dot(N, V), NDOTV_MIN)
    ndh = _dot(N, H)
    vdh = _dot(V, H)
    fw = ((1.0 - np.abs(vdh)) ** 5)[..., None]
    D = ggx_D(ndh, roughness)
    vis = smith_vis(np.maximum(ndl, 0.0), ndv, roughness)   # only used where N.L > 0
    spec = np.where(ndl > 0, vis * D, 0.0)[..., None]
    fd = F0_DIELECTRIC + (1.0 - F0_DIELECTRIC) * fw
    dielectric = base / math.pi * (1.0 - fd) + spec * fd          # mix(base / pi, spec, fd)
    metal = (base + (1.0 - base) * fw) * spec
    return dielectric * (1.0 - metallic) + metal * metallic        # mix(dielectric, metal, metallic)


def material_params(mat: dict):
    """(base, metallic, roughness, emissive) of a scene material dict, with the contract's defaults."""
    base = np.array(mat.get("base_color", mat.get("diffuse", [0.8, 0.8, 0.8])), np.float64)
    metallic = float(mat.get("metallic", 0.0))
    roughness = float(mat.get("roughness", 0.5))
    emissive = np.array(mat.get("emissive", [0, 0, 0]), np.float64) * float(mat.get("emissive_strength", 1.0))
    return base, metallic, roughness, emissive


def light_terms(P: np.ndarray, lt: dict):
    """(C, L, att * cone) of one directional, point or spot light at points P (..., 3), as the
    contract's "Lighting" section reads the scene dict (``contract_lighting.light_geometry``)."""
    C, L, att, spot = light_geometry(np.asarray(P, np.float64), lt)
    return np.asarray(C, np.float64), L, att * spot


def pbr_direct(P, N, eye, lights, mat, ambient: bool = True, occlusion=1.0, samples: int = 32) -> np.ndarray:
    """Linear RGB radiance (unclamped) of a ``shading: pbr`` surface at points P (..., 3) with
    unit normals N, seen from ``eye``: the sum over directional, point and spot lights of
    ``C * att * cone * max(N.L, 0) * f``, plus ``emissive * emissive_strength``. With ``ambient``,
    each ``ambient`` light of colour A (x intensity) adds what a uniform environment of radiance
    A does (:func:`ibl_uniform`, times ``occlusion``); lights' own ``ambient`` keys play no part
    in pbr. ``lights`` and ``mat`` as written in a scene (texture: not applied here)."""
    P = np.asarray(P, np.float64)
    N = np.asarray(N, np.float64)
    V = _normalize(np.asarray(eye, np.float64) - P)
    base, metallic, roughness, emissive = material_params(mat)
    total = np.zeros(P.shape)
    for lt in lights:
        if lt["type"] == "ambient":
            if ambient:
                A = np.array(lt.get("color", [1, 1, 1]), np.float64) * lt.get("intensity", 1.0)
                env = ibl_uniform(N, V, base, metallic, roughness, A, samples=samples)
                total += env * np.asarray(occlusion, np.float64)[..., None]
            continue
        C, L, att = light_terms(P, lt)
        ndl = np.maximum(_dot(N, L), 0.0)
        f = brdf_direct(N, V, L, base, metallic, roughness)
        total += C * (att * ndl)[..., None] * f
    return total + emissive


# --------------------------------------------------------------------------------------------
# Split-sum BRDF lookup table, by quadrature
# --------------------------------------------------------------------------------------------

def _u_of_cos_h(ch, a2):
    """The GGX sampling variable u in [0, 1] whose half vector makes cos(theta_h) = ch:
    the inverse of cos(theta_h) = sqrt((1 - u) / (1 + (a^2 - 1) u))."""
    c2 = ch * ch
    return (1.0 - c2) / (1.0 + c2 * (a2 - 1.0))


def brdf_lut(n_dot_v, roughness, samples: int = 64):
    """The split-sum scale A and bias B on F0 (``specular = F0 * A + B`` for Schlick's Fresnel
    with F90 = 1), for N.V and perceptual roughness (alpha = roughness^2), each broadcastable;
    returns (A, B) arrays of the broadcast shape. The integrals, over light directions L with
    H = normalize(V + L), Fc = (1 - V.H)^5 and the height-correlated Smith visibility
    ``Vis = 0.5 / (N.L sqrt(N.V^2 (1 - a^2) + a^2) + N.V sqrt(N.L^2 (1 - a^2) + a^2))``:

        A = ∫ (1 - Fc) Vis D N.L dω_L,   B = ∫ Fc Vis D N.L dω_L

    which is what the Khronos glTF Sample Viewer's ``LUT()`` (ibl_filtering.frag) estimates by
    GGX importance sampling (its sample weight ``4 Vis V.H N.L / N.H``). Here: a deterministic
    tensor Gauss-Legendre rule (``samples`` x ``samples`` nodes in each of two pieces) in the
    GGX sampling variable u and the azimuth of H, the domain split where the N.L > 0 horizon
    starts to cut the azimuth range, that range integrated exactly, and a quadratic change of
    variable at the end where it closes: about 7 digits at the default 64 (at N.V >= 0.05).
    N.V is clamped to [1e-4, 1], roughness to [0, 1]; nothing is clamped to 0.045 here."""
    nov = np.clip(np.asarray(n_dot_v, np.float64), NDOTV_MIN, 1.0)
    r = np.clip(np.asarray(roughness, np.float64), 0.0, 1.0)
    nov, r = np.broadcast_arrays(nov, r)
    shape = nov.shape
    cv = nov.reshape(-1, 1, 1)
    a2 = np.maximum(r.reshape(-1, 1, 1) ** 4, 1e-12)
    sv = np.sqrt(np.maximum(1.0 - cv * cv, 0.0))
    # H at the azimuth away from V (phi = pi) reflects V to the horizon at cos(theta_h) = ch1:
    # for smaller tilts every azimuth sees N.L > 0. Towards V (phi = 0) at ch2: beyond, none.
    u1 = _u_of_cos_h(cv / np.sqrt(2.0 - 2.0 * sv), a2)
    u2 = _u_of_cos_h(cv / np.sqrt(2.0 + 2.0 * sv), a2)
    x, w = np.polynomial.legendre.leggauss(samples)
    s = (0.5 * (x + 1.0))[:, None]
    ws = (0.5 * w)[:, None]
    t = (0.5 * (x + 1.0))[None, :]
    wt = (0.5 * w)[None, :]
    A = np.zeros(cv.shape[0])
    B = np.zeros(cv.shape[0])
    for piece in (0, 1):
        if piece == 0:                  # u in [0, u1]: the whole azimuth range
            u, wu = u1 * s, u1 * ws
        else:                           # u in [u1, u2]: u = u2 - (u2 - u1)(1 - s)^2, smooth at u2
            u = u2 - (u2 - u1) * (1.0 - s) ** 2
            wu = (u2 - u1) * 2.0 * (1.0 - s) * ws
        ch = np.sqrt(np.clip((1.0 - u) / (1.0 + (a2 - 1.0) * u), 0.0, 1.0))
        sh = np.sqrt(np.maximum(1.0 - ch * ch, 0.0))
        if piece == 0:
            phimax = np.full(ch.shape, math.pi)
        else:                           # N.L > 0  <=>  cos(phi) > c0
            with np.errstate(divide="ignore", invalid="ignore"):
                c0 = cv * (1.0 - 2.0 * ch * ch) / (2.0 * sv * sh * ch)
            phimax = np.arccos(np.clip(np.nan_to_num(c0, nan=1.0, posinf=1.0, neginf=-1.0), -1.0, 1.0))
        phi = t * phimax
        vdh = sv * sh * np.cos(phi) + cv * ch
        ndl = np.maximum(2.0 * vdh * ch - cv, 0.0)
        vis = 0.5 / (ndl * np.sqrt(cv * cv * (1.0 - a2) + a2) + cv * np.sqrt(ndl * ndl * (1.0 - a2) + a2))
        # pdf of H over solid angle: D N.H; dω_L = 4 V.H dω_H; the azimuth range is [0, pi]
        # (symmetric about the plane of N and V) of the full 2 pi: weight phimax / pi
        g = 4.0 * vis * vdh * ndl / np.maximum(ch, 1e-300) * (wu * wt * phimax / math.pi)
        fc = (1.0 - np.clip(vdh, 0.0, 1.0)) ** 5
        A += ((1.0 - fc) * g).sum((-2, -1))
        B += (fc * g).sum((-2, -1))
    return A.reshape(shape), B.reshape(shape)


# --------------------------------------------------------------------------------------------
# Environment light: split sum + Fdez-Aguera multiple scattering (glTF Sample Viewer)
# --------------------------------------------------------------------------------------------

def ibl_ggx_fresnel(n_dot_v, roughness, F0, ms: bool = True, samples: int = 32, lut=None):
    """The Sample Viewer's ``getIBLGGXFresnel`` (specularWeight 1): FssEss (+ FmsEms with ``ms``)
    for F0 (..., 3). ``lut``: an (A, B) pair to use instead of :func:`brdf_lut`."""
    nov = np.clip(np.asarray(n_dot_v, np.float64), 0.0, 1.0)
    r = np.asarray(roughness, np.float64)
    A, B = brdf_lut(nov, r, samples) if lut is None else (np.asarray(lut[0]), np.asarray(lut[1]))
    A, B, nov, r = A[..., None], B[..., None], nov[..., None], np.asarray(r)[..., None]
    F0 = np.asarray(F0, np.float64)
    Fr = np.maximum(1.0 - r, F0) - F0
    k_S = F0 + Fr * (1.0 - nov) ** 5
    FssEss = k_S * A + B
    if not ms:
        return FssEss
    Ems = 1.0 - (A + B)
    F_avg = F0 + (1.0 - F0) / 21.0
    FmsEms = Ems * FssEss * F_avg / (1.0 - F_avg * Ems)
    return FssEss + FmsEms


def ibl_uniform(N, V, base, metallic, roughness, L_env, ms: bool = True, samples: int = 32,
                clamp_roughness: bool = True) -> np.ndarray:
    """What a pbr surface shows under a uniform environment of radiance ``L_env`` (scalar or
    RGB): diffuse radiance ``base * L_env`` (Lambertian irradiance / pi), prefiltered specular
    radiance ``L_env``, combined as the Sample Viewer does:
    ``mix(mix(diffuse, specular, G(0.04)), G(base) * specular, metallic)`` with
    ``G = FssEss + FmsEms`` (:func:`ibl_ggx_fresnel`; ``ms=False`` drops FmsEms). The roughness
    is clamped to [0.045, 1] as for direct light unless ``clamp_roughness`` is false.
    Base 1 and ``ms`` give exactly ``L_env`` at any roughness, metal or not."""
    N = np.asarray(N, np.float64)
    V = np.asarray(V, np.float64)
    nov = np.clip(_dot(N, V), 0.0, 1.0)
    r = _scalar_field(roughness)
    r = np.clip(r, ROUGHNESS_MIN, 1.0) if clamp_roughness else np.clip(r, 0.0, 1.0)
    r = np.broadcast_to(r, nov.shape)
    base = np.broadcast_to(np.asarray(base, np.float64), nov.shape + (3,))
    L_env = np.asarray(L_env, np.float64)
    metallic = np.broadcast_to(_scalar_field(metallic), nov.shape)[..., None]
    # the LUT on distinct (N.V, roughness) pairs only, in chunks (images have many equal values)
    pairs, inverse = np.unique(np.stack([nov.ravel(), r.ravel()], -1), axis=0, return_inverse=True)
    A = np.empty(len(pairs))
    B = np.empty(len(pairs))
    for i in range(0, len(pairs), 2048):
        A[i:i + 2048], B[i:i + 2048] = brdf_lut(pairs[i:i + 2048, 0], pairs[i:i + 2048, 1], samples)
    inverse = inverse.reshape(-1)
    A = A[inverse].reshape(nov.shape)
    B = B[inverse].reshape(nov.shape)
    diffuse = base * L_env
    specular = np.broadcast_to(L_env, diffuse.shape)
    g_d = ibl_ggx_fresnel(nov, r, np.full(3, F0_DIELECTRIC), ms, lut=(A, B))
    g_m = ibl_ggx_fresnel(nov, r, base, ms, lut=(A, B))
    dielectric = diffuse * (1.0 - g_d) + specular * g_d             # mix(diffuse, specular, g_d)
    metal = g_m * specular
    return dielectric * (1.0 - metallic) + metal * metallic


# --------------------------------------------------------------------------------------------
# Tone mapping: linear RGB (..., 3) -> display-linear RGB in [0, 1] (before the sRGB encoding)
# --------------------------------------------------------------------------------------------

def apply_exposure(c, stops) -> np.ndarray:
    """``output.exposure``: the linear colour times 2^stops, before the tone-mapping operator."""
    return np.asarray(c, np.float64) * 2.0 ** np.asarray(stops, np.float64)


PBR_NEUTRAL_START_COMPRESSION = 0.8 - 0.04
PBR_NEUTRAL_DESATURATION = 0.15


def tonemap_pbr_neutral(c) -> np.ndarray:
    """Khronos PBR Neutral (the published reference code), then clamped to [0, 1]."""
    c = np.array(c, np.float64)
    x = c.min(-1, keepdims=True)
    offset = np.where(x < 0.08, x - 6.25 * x * x, 0.04)
    c = c - offset
    peak = c.max(-1, keepdims=True)
    d = 1.0 - PBR_NEUTRAL_START_COMPRESSION
    with np.errstate(divide="ignore", invalid="ignore"):
        new_peak = 1.0 - d * d / (peak + d - PBR_NEUTRAL_START_COMPRESSION)
        scaled = c * (new_peak / peak)
    g = 1.0 - 1.0 / (PBR_NEUTRAL_DESATURATION * (peak - new_peak) + 1.0)
    compressed = scaled * (1.0 - g) + new_peak * g                   # mix(color, vec3(newPeak), g)
    out = np.where(peak < PBR_NEUTRAL_START_COMPRESSION, c, compressed)
    return np.clip(out, 0.0, 1.0)


# Stephen Hill's fit (BakingLab ACES.hlsl), as the glTF Sample Viewer's tonemapping.glsl has it;
# rows here (the HLSL source's rows; the GLSL mat3 constructor lists these as its columns)
ACES_INPUT_MAT = np.array([            # sRGB => XYZ => D65_2_D60 => AP1 => RRT_SAT
    [0.59719, 0.35458, 0.04823],
    [0.07600, 0.90834, 0.01566],
    [0.02840, 0.13383, 0.83777],
])
ACES_OUTPUT_MAT = np.array([           # ODT_SAT => XYZ => D60_2_D65 => sRGB
    [1.60475, -0.53108, -0.07367],
    [-0.10208, 1.10813, -0.00605],
    [-0.00327, -0.07276, 1.07602],
])


def _apply(M, c):
    return np.asarray(c, np.float64) @ np.asarray(M).T


def rrt_and_odt_fit(v):
    a = v * (v + 0.0245786) - 0.000090537
    b = v * (0.983729 * v + 0.4329510) + 0.238081
    return a / b


def tonemap_aces_hill(c) -> np.ndarray:
    """ACES, Stephen Hill's fit: input matrix, RRTAndODTFit, output matrix, clamp (no 1/0.6 boost)."""
    return np.clip(_apply(ACES_OUTPUT_MAT, rrt_and_odt_fit(_apply(ACES_INPUT_MAT, c))), 0.0, 1.0)


# three.js AgXToneMapping (tonemapping_pars_fragment.glsl.js, after Filament and Blender). The
# GLSL source writes each matrix as mat3(vec3 column0, vec3 column1, vec3 column2); the numpy
# rows below are the transposes, so that M @ c here is GLSL's M * c.
LINEAR_SRGB_TO_LINEAR_REC2020 = np.array([
    [0.6274, 0.0691, 0.0164],
    [0.3293, 0.9195, 0.0880],
    [0.0433, 0.0113, 0.8956],
]).T
LINEAR_REC2020_TO_LINEAR_SRGB = np.array([
    [1.6605, -0.1246, -0.0182],
    [-0.5876, 1.1329, -0.1006],
    [-0.0728, -0.0083, 1.1187],
]).T
AGX_INSET_MATRIX = np.array([
    [0.856627153315983, 0.137318972929847, 0.11189821299995],
    [0.0951212405381588, 0.761241990602591, 0.0767994186031903],
    [0.0482516061458583, 0.101439036467562, 0.811302368396859],
]).T
AGX_OUTSET_MATRIX = np.array([
    [1.1271005818144368, -0.1413297634984383, -0.14132976349843826],
    [-0.11060664309660323, 1.157823702216272, -0.11060664309660294],
    [-0.016493938717834573, -0.016493938717834257, 1.2519364065950405],
]).T
AGX_MIN_EV = -12.47393     # log2(2^-10 * 0.18)
AGX_MAX_EV = 4.026069      # log2(2^6.5 * 0.18)


def agx_default_contrast_approx(x):
    """three.js's ``agxDefaultContrastApprox``: 15.5 x^6 - 40.14 x^5 + 31.96 x^4 - 6.868 x^3
    + 0.4298 x^2 + 0.1191 x - 0.00232, in Horner order (as tonemap.glsl, where float32 needs it)."""
    return (((((15.5 * x - 40.14) * x + 31.96) * x - 6.868) * x + 0.4298) * x + 0.1191) * x - 0.00232


def tonemap_agx(c) -> np.ndarray:
    """Blender's AgX as three.js's ``AgXToneMapping`` (toneMappingExposure = 1: ggl applies its
    exposure before the operator): sRGB -> Rec.2020, inset, log2 encoding between min_ev and
    max_ev, the sigmoid polynomial, outset, pow 2.2, Rec.2020 -> sRGB, clamp."""
    v = _apply(LINEAR_SRGB_TO_LINEAR_REC2020, c)
    v = _apply(AGX_INSET_MATRIX, v)
    v = np.log2(np.maximum(v, 1e-10))
    v = np.clip((v - AGX_MIN_EV) / (AGX_MAX_EV - AGX_MIN_EV), 0.0, 1.0)
    v = agx_default_contrast_approx(v)
    v = _apply(AGX_OUTSET_MATRIX, v)
    v = np.maximum(v, 0.0) ** 2.2
    v = _apply(LINEAR_REC2020_TO_LINEAR_SRGB, v)
    return np.clip(v, 0.0, 1.0)


TONEMAPS = {"pbr_neutral": tonemap_pbr_neutral, "aces": tonemap_aces_hill, "agx": tonemap_agx,
            "none": lambda c: np.clip(np.asarray(c, np.float64), 0.0, 1.0)}


def tonemap(c, mode: str = "none", exposure: float = 0.0) -> np.ndarray:
    """``output.tone_mapping`` / ``output.exposure``: exposure first, then the operator."""
    return TONEMAPS[mode](apply_exposure(c, exposure))


# --------------------------------------------------------------------------------------------
# Equirectangular mapping
# --------------------------------------------------------------------------------------------

def equirect_uv(d) -> np.ndarray:
    """The contract's equirect mapping of view directions d (..., 3) (normalised here):
    ``u = 0.5 + atan2(d.x, -d.z) / (2 pi)``, ``v = 0.5 - asin(d.y) / pi`` (v = 0 at the top row).
    Returns (..., 2)."""
    d = _normalize(d)
    u = 0.5 + np.arctan2(d[..., 0], -d[..., 2]) / (2.0 * math.pi)
    v = 0.5 - np.arcsin(np.clip(d[..., 1], -1.0, 1.0)) / math.pi
    return np.stack([u, v], -1)
