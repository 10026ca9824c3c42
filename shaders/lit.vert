// Surface vertex shader: instanced model matrices; per-vertex lighting when PER_VERTEX is set.

#include "include/pass.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
#ifdef HAS_VERTEX_COLOR
in vec3 in_color;
#endif
#ifdef HAS_NORMAL_MAP
in vec4 in_tangent;        // xyz unit tangent, w handedness (assets/tangents.py)
out vec4 v_tangent;
#endif
in mat4 in_model;          // per instance
in mat3 in_normal_matrix;  // per instance: inverse-transpose of the model's 3x3
#include "include/mesh_inputs.glsl"
#ifdef SKINNED
#include "include/skin.glsl"
#endif

#ifdef UV_TRANSFORM
uniform mat3 u_uv_matrix;  // KHR_texture_transform (with rotation)
#else
uniform vec2 u_uv_scale;
uniform vec2 u_uv_offset;
#endif
#ifdef POINTS
uniform float u_point_size;   // pixels
#endif
uniform vec3 u_mat_ambient;
uniform vec3 u_mat_diffuse;

out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
#ifdef UV_OTHER
out vec2 v_uv2;            // the other uv set, for maps that read it (glTF texCoord), untransformed
#endif
#ifdef UV_RAW
out vec2 v_uv_raw;         // the material's uv set untransformed, for maps with their own transform
#endif
out vec3 v_color;          // vertex colour, or the lit colour with PER_VERTEX
#ifdef VERTEX_ALPHA
out float v_alpha;         // glTF COLOR_0's alpha: multiplies the material's
#endif

#if defined(PER_VERTEX) && !defined(UNLIT)
#include "include/lighting.glsl"
#endif
#if defined(PER_VERTEX) && defined(RECEIVE_SHADOWS)
out vec3 v_shadowed[RECEIVE_SHADOWS];   // per shadow map: its light's diffuse + specular (lit.frag shadows it)
#endif

void main() {
#ifdef SKINNED
    mat4 skin = skin_matrix();
    vec4 world = in_model * (skin * vec4(in_position, 1.0));
    v_normal = in_normal_matrix * (transpose(inverse(mat3(skin))) * in_normal);
#else
    vec4 world = in_model * vec4(in_position, 1.0);
    v_normal = in_normal_matrix * in_normal;
#endif
    v_world = world.xyz;
#ifdef HAS_NORMAL_MAP
    mat3 m3 = mat3(in_model);            // tangents follow the surface; a mirroring model flips w
#ifdef SKINNED
    m3 = m3 * mat3(skin);
#endif
    v_tangent = vec4(m3 * in_tangent.xyz, determinant(m3) < 0.0 ? -in_tangent.w : in_tangent.w);
#endif
#ifdef UV_SET_1
    vec2 uv_in = in_uv1;
#else
    vec2 uv_in = in_uv;
#endif
#ifdef UV_OTHER
#ifdef UV_SET_1
    v_uv2 = in_uv;
#else
    v_uv2 = in_uv1;
#endif
#endif
#ifdef UV_RAW
    v_uv_raw = uv_in;
#endif
#ifdef UV_TRANSFORM
    v_uv = (u_uv_matrix * vec3(uv_in, 1.0)).xy;
#else
    v_uv = uv_in * u_uv_scale + u_uv_offset;
#endif
#ifdef POINTS
    gl_PointSize = u_point_size;
#endif
#ifdef VERTEX_ALPHA
    v_alpha = in_color_alpha;
#endif
#ifdef HAS_VERTEX_COLOR
    vec3 tint = in_color;
#else
    vec3 tint = vec3(1.0);
#endif
#if defined(PER_VERTEX) && !defined(UNLIT)
    v_color = shade(v_world, normalize(v_normal), u_mat_ambient * tint, u_mat_diffuse * tint);
#ifdef RECEIVE_SHADOWS
    for (int s = 0; s < RECEIVE_SHADOWS; ++s) v_shadowed[s] = g_shadowed[s];
#endif
#else
    v_color = tint;
#endif
    gl_Position = u_view_projection * world;
}
