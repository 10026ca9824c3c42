// Tone mapping of CONTRACT.md ("Physically based shading, environment light, tone mapping"):
// linear RGB in, display-linear RGB in [0, 1] out (before the sRGB encoding). Exposure
// (2^exposure) is applied by the caller before these. A transliteration of the numpy references
// in tests/contract_pbr.py (same constants, same order of operations); GLSL 330 compatible.
//
// Matrices: GLSL mat3 constructors are COLUMN-major: mat3(vec3 a, vec3 b, vec3 c) has columns
// a, b, c, and M * v = a * v.x + b * v.y + c * v.z. The numpy references hold the transposes
// (their rows are the vec3s below).

// Khronos PBR Neutral (the published reference code), clamped.
vec3 tonemap_pbr_neutral(vec3 color) {
    const float start_compression = 0.8 - 0.04;
    const float desaturation = 0.15;
    float x = min(color.r, min(color.g, color.b));
    float offset = x < 0.08 ? x - 6.25 * x * x : 0.04;
    color -= offset;
    float peak = max(color.r, max(color.g, color.b));
    if (peak < start_compression) return clamp(color, 0.0, 1.0);
    const float d = 1.0 - start_compression;
    float new_peak = 1.0 - d * d / (peak + d - start_compression);
    color *= new_peak / peak;
    float g = 1.0 - 1.0 / (desaturation * (peak - new_peak) + 1.0);
    return clamp(mix(color, vec3(new_peak), g), 0.0, 1.0);
}

// ACES, Stephen Hill's fit as in the glTF Sample Viewer (no 1/0.6 exposure boost).
vec3 tonemap_aces_rrt_odt_fit(vec3 v) {
    vec3 a = v * (v + 0.0245786) - 0.000090537;
    vec3 b = v * (0.983729 * v + 0.4329510) + 0.238081;
    return a / b;
}

vec3 tonemap_aces(vec3 color) {
    // sRGB => XYZ => D65_2_D60 => AP1 => RRT_SAT; column-major: each vec3 is a COLUMN
    const mat3 aces_input = mat3(
        vec3(0.59719, 0.07600, 0.02840),
        vec3(0.35458, 0.90834, 0.13383),
        vec3(0.04823, 0.01566, 0.83777));
    // ODT_SAT => XYZ => D60_2_D65 => sRGB; column-major: each vec3 is a COLUMN
    const mat3 aces_output = mat3(
        vec3(1.60475, -0.10208, -0.00327),
        vec3(-0.53108, 1.10813, -0.07276),
        vec3(-0.07367, -0.00605, 1.07602));
    color = aces_input * color;
    color = tonemap_aces_rrt_odt_fit(color);
    color = aces_output * color;
    return clamp(color, 0.0, 1.0);
}

// Blender's AgX as three.js's AgXToneMapping (toneMappingExposure 1).
// three.js's agxDefaultContrastApprox, 15.5 x^6 - 40.14 x^5 + 31.96 x^4 - 6.868 x^3 + 0.4298 x^2
// + 0.1191 x - 0.00232, the same coefficients in Horner order: its terms reach ~40 where the value
// is ~1, and Horner's float32 rounding error is a third of three.js's power-sum form's.
vec3 tonemap_agx_contrast_approx(vec3 x) {
    return (((((15.5 * x - 40.14) * x + 31.96) * x - 6.868) * x + 0.4298) * x + 0.1191) * x - 0.00232;
}

vec3 tonemap_agx(vec3 color) {
    // linear sRGB -> linear Rec.2020 (ITU-R BT.2407); column-major: each vec3 is a COLUMN
    const mat3 srgb_to_rec2020 = mat3(
        vec3(0.6274, 0.0691, 0.0164),
        vec3(0.3293, 0.9195, 0.0880),
        vec3(0.0433, 0.0113, 0.8956));
    // linear Rec.2020 -> linear sRGB; column-major: each vec3 is a COLUMN
    const mat3 rec2020_to_srgb = mat3(
        vec3(1.6605, -0.1246, -0.0182),
        vec3(-0.5876, 1.1329, -0.1006),
        vec3(-0.0728, -0.0083, 1.1187));
    // AgX inset; column-major: each vec3 is a COLUMN
    const mat3 agx_inset = mat3(
        vec3(0.856627153315983, 0.137318972929847, 0.11189821299995),
        vec3(0.0951212405381588, 0.761241990602591, 0.0767994186031903),
        vec3(0.0482516061458583, 0.101439036467562, 0.811302368396859));
    // AgX outset (the inverse of Filament's AgXOutsetMatrixInv); column-major: each vec3 is a COLUMN
    const mat3 agx_outset = mat3(
        vec3(1.1271005818144368, -0.1413297634984383, -0.14132976349843826),
        vec3(-0.11060664309660323, 1.157823702216272, -0.11060664309660294),
        vec3(-0.016493938717834573, -0.016493938717834257, 1.2519364065950405));
    const float min_ev = -12.47393;     // log2(2^-10 * 0.18)
    const float max_ev = 4.026069;      // log2(2^6.5 * 0.18)
    color = srgb_to_rec2020 * color;
    color = agx_inset * color;
    color = log2(max(color, vec3(1e-10)));
    color = clamp((color - min_ev) / (max_ev - min_ev), 0.0, 1.0);
    color = tonemap_agx_contrast_approx(color);
    color = agx_outset * color;
    color = pow(max(color, vec3(0.0)), vec3(2.2));
    color = rec2020_to_srgb * color;
    return clamp(color, 0.0, 1.0);
}
