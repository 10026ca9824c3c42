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

out vec4 f_color;

#if !defined(PER_VERTEX) && !defined(UNLIT)
#include "include/lighting.glsl"
#endif
#include "include/fog.glsl"

void main() {
#ifdef HAS_TEXTURE
    vec3 tex = texture(u_texture, v_uv).rgb;
#else
    vec3 tex = vec3(1.0);
#endif
#if defined(UNLIT)
    vec3 color = u_mat_diffuse * v_color;
#elif defined(PER_VERTEX)
    vec3 color = v_color;
#else
    vec3 N = normalize(v_normal);
    if (!gl_FrontFacing) N = -N;
    vec3 color = shade(v_world, N, u_mat_ambient * v_color, u_mat_diffuse * v_color);
#endif
    f_color = vec4(apply_fog(color * tex, v_world), 1.0);
}
