// Per-pass data, uploaded once per pass (ggl_cli/gpu/passdata.py packs it, std140; keep the two
// in the same order). Needs MAX_LIGHTS defined (MAX_SHADOWS defaults to 4).
#ifndef MAX_SHADOWS
#define MAX_SHADOWS 4                           // renderlist.MAX_SHADOWS
#endif
layout(std140) uniform PassData {
    mat4 u_view_projection;
    mat4 u_view;
    mat4 u_projection;
    vec3 u_eye;
    float u_time;                               // seconds (frame / fps)
    vec3 u_ambient;                             // sum of ambient lights
    int u_light_count;
    int u_light_type[MAX_LIGHTS];               // 1 directional, 2 point, 3 spot
    vec3 u_light_position[MAX_LIGHTS];
    vec3 u_light_direction[MAX_LIGHTS];         // unit, the way the light travels
    vec3 u_light_color[MAX_LIGHTS];             // colour * intensity
    vec3 u_light_ambient[MAX_LIGHTS];
    vec3 u_light_attenuation[MAX_LIGHTS];       // constant, linear, quadratic
    vec3 u_light_cone[MAX_LIGHTS];              // cos(outer/2), cos(inner/2), exponent
    vec3 u_fog_color;
    int u_fog_mode;                             // 0 none, 1 linear, 2 exp, 3 exp2, 4 power
    vec4 u_fog_a;                               // start, end, density, mul
    vec4 u_fog_b;                               // power, min, max, unused
    int u_light_shadow[MAX_LIGHTS];             // index into the u_shadow_* arrays, -1: no shadow
    mat4 u_shadow_matrix[6 * MAX_SHADOWS];      // world -> map texture coordinates (6 per point light)
    vec4 u_shadow_info[MAX_SHADOWS];            // kind (1 directional, 2 point, 3 spot), first matrix, light, texel
    vec4 u_shadow_filter[MAX_SHADOWS];          // bias, softness (texels), 1 / map width, 1 / map height
};
