// Shadow maps of CONTRACT.md ("Shadows"): how much of light u_shadow_info[s].z reaches a point.
// Needs include/pass.glsl (the u_shadow_* members) and RECEIVE_SHADOWS = the number of maps
// (1..MAX_SHADOWS: map s is the sampler u_shadow_map<s>, compare mode "<=", so each tap is a
// hardware 2x2 PCF). Fragment shaders only.
//
// Bias (u_shadow_filter.x scales both; 0 turns them off): the lookup point is pushed along the
// surface normal by SHADOW_NORMAL_OFFSET texels (world size at the point), and the casters'
// depths are pushed away with a slope-scaled polygon offset (compile/shadows.py). Filter: an
// n x n grid of bilinear compare taps, n = ceil(2 * softness) (at most 6), spread over the
// radius u_shadow_filter.y = softness in texels (up to 1/2 a texel: one tap). Outside the map
// (directional, spot) and beyond its far plane a point counts as lit.

#define SHADOW_NORMAL_OFFSET 1.5

uniform sampler2DShadow u_shadow_map0;
#if RECEIVE_SHADOWS > 1
uniform sampler2DShadow u_shadow_map1;
#endif
#if RECEIVE_SHADOWS > 2
uniform sampler2DShadow u_shadow_map2;
#endif
#if RECEIVE_SHADOWS > 3
uniform sampler2DShadow u_shadow_map3;
#endif

float shadow_tap(int s, vec3 p) {
#if RECEIVE_SHADOWS > 1
    if (s == 1) return textureLod(u_shadow_map1, p, 0.0);
#endif
#if RECEIVE_SHADOWS > 2
    if (s == 2) return textureLod(u_shadow_map2, p, 0.0);
#endif
#if RECEIVE_SHADOWS > 3
    if (s == 3) return textureLod(u_shadow_map3, p, 0.0);
#endif
    return textureLod(u_shadow_map0, p, 0.0);
}

// The face (0..5: +X -X +Y -Y +Z -Z) of a point light's atlas that direction d falls in,
// and the distance along that face's axis.
int shadow_face(vec3 d, out float axial) {
    vec3 a = abs(d);
    if (a.x >= a.y && a.x >= a.z) { axial = a.x; return d.x > 0.0 ? 0 : 1; }
    if (a.y >= a.z) { axial = a.y; return d.y > 0.0 ? 2 : 3; }
    axial = a.z;
    return d.z > 0.0 ? 4 : 5;
}

// 1 where shadow map s sees the light reach P, 0 in its shadow, filtered in between.
// N: the unit normal of the shaded side of the surface.
// kind (1 directional, 2 point, 3 spot) and n (taps per axis) are the map's compile-time
// constants SHADOW_KIND_<s> and SHADOW_TAPS_<s> (see shadow_visibility_of below), so the
// compiler drops the other kinds' code and unrolls the filter grid.
float shadow_visibility(int s, int kind, int n, vec3 P, vec3 N) {
    vec4 info = u_shadow_info[s];
    vec4 filt = u_shadow_filter[s];
    int light = int(info.z + 0.5);
    float texel = info.w;                       // world size of a texel (per unit of distance: spot, point)
    float axial = 1.0;
    if (kind == 3) axial = dot(P - u_light_position[light], u_light_direction[light]);
    else if (kind == 2) shadow_face(P - u_light_position[light], axial);
    vec3 Po = P + N * (SHADOW_NORMAL_OFFSET * filt.x * texel * max(axial, 0.0));
    int face = 0;
    if (kind == 2) face = shadow_face(Po - u_light_position[light], axial);
    vec4 q = u_shadow_matrix[int(info.y + 0.5) + face] * vec4(Po, 1.0);
    if (q.w <= 0.0) return 1.0;                 // behind a spot light
    vec3 p = q.xyz / q.w;
    if (p.z >= 1.0) return 1.0;                 // beyond the far plane
    if (kind != 2 && (p.x < 0.0 || p.y < 0.0 || p.x > 1.0 || p.y > 1.0)) return 1.0;
    float r = filt.y;                           // n = clamp(ceil(2 r), 1, 6): taps at most a texel apart
    if (n == 1) return shadow_tap(s, p);
    float step = 2.0 * r / float(n);
    float first = -0.5 * step * float(n - 1);
    float sum = 0.0;
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) {
            vec2 o = (first + vec2(float(i), float(j)) * step) * filt.zw;
            sum += shadow_tap(s, vec3(p.xy + o, p.z));
        }
    }
    return sum / float(n * n);
}

// Visibility through map s (a literal 0..3) with its kind and filter fixed at compile time.
#define shadow_visibility_of(s, P, N) shadow_visibility(s, SHADOW_KIND_##s, SHADOW_TAPS_##s, P, N)

// Every map's visibility at P (normal N), once per fragment, outside the light loops.
void shadow_visibilities(vec3 P, vec3 N, out float vis[RECEIVE_SHADOWS]) {
    vis[0] = shadow_visibility_of(0, P, N);
#if RECEIVE_SHADOWS > 1
    vis[1] = shadow_visibility_of(1, P, N);
#endif
#if RECEIVE_SHADOWS > 2
    vis[2] = shadow_visibility_of(2, P, N);
#endif
#if RECEIVE_SHADOWS > 3
    vis[3] = shadow_visibility_of(3, P, N);
#endif
}
