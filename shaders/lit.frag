// Surface fragment shader: per-pixel Blinn/Phong, per-vertex result, or unlit; texture modulates.

#include "include/pass.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_color;

uniform vec3 u_mat_ambient;
uniform vec3 u_mat_diffuse;
#ifdef HAS_TEXTURE
uniform sampler2D u_texture;
#endif
#if defined(TRANSPARENT) || defined(ALPHA_CUTOFF)
uniform float u_opacity;            // alpha = opacity * texture alpha * map_d
#endif
#ifdef ALPHA_CUTOFF
uniform float u_alpha_cutoff;       // fragments with alpha below it are discarded
#endif
#ifdef HAS_ALPHA_MAP
uniform sampler2D u_alpha_map;      // MTL map_d, linear
uniform vec4 u_alpha_weights;       // which of its channels: (0,0,0,1) alpha or the luma weights
#endif

out vec4 f_color;

#if !defined(PER_VERTEX) && !defined(UNLIT)
#include "include/lighting.glsl"
#endif
#include "include/fog.glsl"
#if defined(PER_VERTEX) && defined(RECEIVE_SHADOWS)
in vec3 v_shadowed[RECEIVE_SHADOWS];    // lit.vert: the shadowed lights' terms, shadowed here per pixel
#include "include/shadow.glsl"
#endif

void main() {
#ifdef HAS_TEXTURE
    vec3 tex = texture(u_texture, v_uv).rgb;
#else
    vec3 tex = vec3(1.0);
#endif
#if defined(TRANSPARENT) || defined(ALPHA_CUTOFF)
    float alpha = u_opacity;
#ifdef HAS_TEXTURE
    alpha *= texture(u_texture, v_uv).a;
#endif
#ifdef HAS_ALPHA_MAP
    alpha *= dot(texture(u_alpha_map, v_uv), u_alpha_weights);
#endif
#ifdef ALPHA_CUTOFF
    if (alpha < u_alpha_cutoff) discard;
#endif
#endif
#if defined(UNLIT)
    vec3 color = u_mat_diffuse * v_color;
#elif defined(PER_VERTEX)
    vec3 color = v_color;
#ifdef RECEIVE_SHADOWS
    vec3 Ns = gl_FrontFacing ? normalize(v_normal) : -normalize(v_normal);
    color += shadow_visibility_of(0, v_world, Ns) * v_shadowed[0];
#if RECEIVE_SHADOWS > 1
    color += shadow_visibility_of(1, v_world, Ns) * v_shadowed[1];
#endif
#if RECEIVE_SHADOWS > 2
    color += shadow_visibility_of(2, v_world, Ns) * v_shadowed[2];
#endif
#if RECEIVE_SHADOWS > 3
    color += shadow_visibility_of(3, v_world, Ns) * v_shadowed[3];
#endif
#endif
#else
    vec3 N = normalize(v_normal);
    if (!gl_FrontFacing) N = -N;
    vec3 color = shade(v_world, N, u_mat_ambient * v_color, u_mat_diffuse * v_color);
#endif
#ifdef TRANSPARENT
    f_color = vec4(apply_fog(color * tex, v_world), alpha);   // blended: a * C + (1 - a) * behind
#else
    f_color = vec4(apply_fog(color * tex, v_world), 1.0);
#endif
}
