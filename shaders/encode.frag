// Output encode pass: resolves MSAA (the box average of the samples, in linear light), then
// exposure (EXPOSURE: times 2^exposure) and tone mapping (TONEMAP 1 pbr_neutral, 2 aces, 3 agx;
// include/tonemap.glsl), then linear colour -> 8-bit with the sRGB curve (SRGB) or a plain clamp.
#ifdef SAMPLES
uniform sampler2DMS u_source;
#else
uniform sampler2D u_source;
#endif
out vec4 f_color;
#ifdef EXPOSURE
uniform float u_exposure_scale;     // 2^output.exposure
#endif
#ifdef TONEMAP
#include "include/tonemap.glsl"
#endif

vec3 srgb_encode(vec3 c) {
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, vec3(lessThanEqual(c, vec3(0.0031308))));
}

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
#ifdef SAMPLES
    vec3 sum = vec3(0.0);
    for (int i = 0; i < SAMPLES; ++i) sum += texelFetch(u_source, p, i).rgb;
    vec3 c = sum / float(SAMPLES);
#else
    vec3 c = texelFetch(u_source, p, 0).rgb;
#endif
#ifdef EXPOSURE
    c *= u_exposure_scale;
#endif
#if TONEMAP == 1
    c = tonemap_pbr_neutral(c);
#elif TONEMAP == 2
    c = tonemap_aces(c);
#elif TONEMAP == 3
    c = tonemap_agx(c);
#endif
    c = clamp(c, 0.0, 1.0);
#ifdef SRGB
    c = srgb_encode(c);
#endif
    f_color = vec4(c, 1.0);
}
