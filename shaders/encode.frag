// Output encode pass: linear HDR colour -> 8-bit, with the sRGB curve (SRGB) or plain clamp.
uniform sampler2D u_source;
out vec4 f_color;

vec3 srgb_encode(vec3 c) {
    vec3 lo = c * 12.92;
    vec3 hi = 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055;
    return mix(hi, lo, vec3(lessThanEqual(c, vec3(0.0031308))));
}

void main() {
    vec3 c = clamp(texelFetch(u_source, ivec2(gl_FragCoord.xy), 0).rgb, 0.0, 1.0);
#ifdef SRGB
    c = srgb_encode(c);
#endif
    f_color = vec4(c, 1.0);
}
