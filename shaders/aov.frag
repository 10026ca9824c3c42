// AOV passes (compile/aov.py), into single-sample float targets, never blended:
//   AOV_DEPTH   r = clamp((z - near) / (far - near), 0, 1), z the eye-space depth
//   AOV_NORMAL  rgb = world normal * 0.5 + 0.5 (back faces: the normal facing the camera)
//   AOV_ID      rgb = the instance's id colour / 255
// The passes clear to depth 1 (far) and colour 0 (no normal, no object).

#include "include/pass.glsl"

#ifdef ALPHA_CUTOFF
in vec2 v_uv;
uniform float u_opacity;            // alpha = opacity * texture alpha * map_d, as lit.frag
uniform float u_alpha_cutoff;
#ifdef HAS_TEXTURE
uniform sampler2D u_texture;
#endif
#ifdef HAS_ALPHA_MAP
uniform sampler2D u_alpha_map;
uniform vec4 u_alpha_weights;
#endif
#endif
#ifdef AOV_DEPTH
in float v_eye_z;
uniform float u_near;
uniform float u_far;
#endif
#ifdef AOV_NORMAL
in vec3 v_normal;
#endif
#ifdef AOV_ID
flat in vec3 v_id;
#endif

out vec4 f_color;

void main() {
#ifdef ALPHA_CUTOFF
    float alpha = u_opacity;
#ifdef HAS_TEXTURE
    alpha *= texture(u_texture, v_uv).a;
#endif
#ifdef HAS_ALPHA_MAP
    alpha *= dot(texture(u_alpha_map, v_uv), u_alpha_weights);
#endif
    if (alpha < u_alpha_cutoff) discard;
#endif
#if defined(AOV_DEPTH)
    f_color = vec4(clamp((v_eye_z - u_near) / (u_far - u_near), 0.0, 1.0), 0.0, 0.0, 1.0);
#elif defined(AOV_NORMAL)
    vec3 n = normalize(v_normal);
    if (!gl_FrontFacing) n = -n;
    f_color = vec4(n * 0.5 + 0.5, 1.0);
#else
    f_color = vec4(v_id / 255.0, 1.0);
#endif
}
