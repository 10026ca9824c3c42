// AOV passes (compile/aov.py): one of AOV_DEPTH, AOV_NORMAL, AOV_ID per program; alpha-cutoff
// materials (ALPHA_CUTOFF, HAS_TEXTURE, HAS_ALPHA_MAP) discard the fragments lit.frag discards.
// Declares the surface vertex layout (the draw feeds the mesh's buffer as it is).
//
// The id pass carries each instance's id colour (0..255 per channel) in the bottom row of its
// model matrix, which an affine transform does not use: in_model[0..2][3]. It is read here and
// the row restored to (0, 0, 0, 1) before the matrix is applied.

#include "include/pass.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec3 in_color;
in vec4 in_tangent;
#include "include/mesh_inputs.glsl"
in mat4 in_model;          // per instance
in mat3 in_normal_matrix;  // per instance: inverse-transpose of the model's 3x3

#ifdef SKINNED
#include "include/skin.glsl"
#endif
#ifdef POINTS
uniform float u_point_size;
#endif
#ifdef ALPHA_CUTOFF
uniform vec2 u_uv_scale;
uniform vec2 u_uv_offset;
out vec2 v_uv;
#endif
#ifdef AOV_DEPTH
out float v_eye_z;         // distance along the view axis
#endif
#ifdef AOV_NORMAL
out vec3 v_normal;         // world space
#endif
#ifdef AOV_ID
flat out vec3 v_id;        // 0..255
#endif

void main() {
    mat4 model = in_model;
#ifdef AOV_ID
    v_id = vec3(model[0][3], model[1][3], model[2][3]);
#endif
    model[0][3] = 0.0;
    model[1][3] = 0.0;
    model[2][3] = 0.0;
    model[3][3] = 1.0;
#ifdef SKINNED
    mat4 skin = skin_matrix();
    vec4 world = model * (skin * vec4(in_position, 1.0));
#else
    vec4 world = model * vec4(in_position, 1.0);
#endif
#ifdef POINTS
    gl_PointSize = u_point_size;
#endif
#ifdef ALPHA_CUTOFF
    v_uv = in_uv * u_uv_scale + u_uv_offset;
#endif
#ifdef AOV_DEPTH
    v_eye_z = -(u_view * world).z;
#endif
#ifdef AOV_NORMAL
#ifdef SKINNED
    v_normal = in_normal_matrix * (transpose(inverse(mat3(skin))) * in_normal);
#else
    v_normal = in_normal_matrix * in_normal;
#endif
#endif
    gl_Position = u_view_projection * world;
}
