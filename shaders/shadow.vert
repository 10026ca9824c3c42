// Shadow-map pass (compile/shadows.py): instanced casters in the light's view, depth only.
// Declares the surface vertex layout (the draw feeds the mesh's buffer as it is); only the
// position and the model matrix are used.

#include "include/pass.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec3 in_color;
in vec4 in_tangent;
#include "include/mesh_inputs.glsl"
in mat4 in_model;          // per instance
in mat3 in_normal_matrix;  // per instance

#ifdef SKINNED
#include "include/skin.glsl"
#endif
#ifdef POINTS
uniform float u_point_size;
#endif

void main() {
#ifdef SKINNED
    gl_Position = u_view_projection * (in_model * (skin_matrix() * vec4(in_position, 1.0)));
#else
    gl_Position = u_view_projection * (in_model * vec4(in_position, 1.0));
#endif
#ifdef POINTS
    gl_PointSize = u_point_size;
#endif
}
