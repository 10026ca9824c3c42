// Composite pass: another pass's colour target drawn across the viewport, times u_tint, opaque
// (insets, offscreen views). EXACT (viewport the size of the source): texel for pixel, no
// filtering, from u_origin, the viewport's bottom-left pixel; else bilinear.
uniform sampler2D u_source;
uniform vec3 u_tint;
#ifdef EXACT
uniform ivec2 u_origin;
#endif
in vec2 v_uv;
out vec4 f_color;
void main() {
#ifdef EXACT
    vec3 c = texelFetch(u_source, ivec2(gl_FragCoord.xy) - u_origin, 0).rgb;
#else
    vec3 c = texture(u_source, v_uv).rgb;
#endif
    f_color = vec4(c * u_tint, 1.0);
}
