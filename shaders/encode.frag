// Output encode pass: resolves MSAA (the box average of the samples, in linear light), then
// linear colour -> 8-bit with the sRGB curve (SRGB) or a plain clamp.
#ifdef SAMPLES
uniform sampler2DMS u_source;
#else
uniform sampler2D u_source;
#endif
out vec4 f_color;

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
    c = clamp(c, 0.0, 1.0);
#ifdef SRGB
    c = srgb_encode(c);
#endif
    f_color = vec4(c, 1.0);
}
