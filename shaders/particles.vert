// Particles: one camera-facing quad per instance (compile/particles.py). The six corners come
// from gl_VertexID (no vertex buffer); each is the particle's centre moved by +-size/2 along the
// view's right and up axes, so the quad faces the camera (parallel to the image plane) at any
// distance, with no point-size limit. The fog visibility is the centre's, the same for the
// whole quad.

#include "include/pass.glsl"
#include "include/fog.glsl"

in vec3 in_center;
in float in_size;
in vec4 in_color;         // linear RGB, alpha

out vec2 v_uv;            // 0..1 across the quad, (0, 0) at the bottom left
out vec4 v_color;
out float v_fog;          // fog visibility f of the centre (1 without fog)

const vec2 CORNERS[6] = vec2[6](vec2(-1.0, -1.0), vec2(1.0, -1.0), vec2(1.0, 1.0),
                                vec2(-1.0, -1.0), vec2(1.0, 1.0), vec2(-1.0, 1.0));

void main() {
    vec2 c = CORNERS[gl_VertexID];
    vec4 eye = u_view * vec4(in_center, 1.0);
    eye.xy += c * (0.5 * in_size);
    gl_Position = u_projection * eye;
    v_uv = 0.5 * c + 0.5;
    v_color = in_color;
    v_fog = u_fog_mode == 0 ? 1.0 : fog_visibility(length(in_center - u_eye));
}
