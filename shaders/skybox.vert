// Skybox: one full-screen triangle on the far plane (z = w: depth 1.0, so with depth test <=
// it shows only where nothing nearer was drawn). Each vertex's ray is the inverse of the
// projection times the view rotation (no translation: the sky is at infinity) times the sky's
// own rotation, so v_dir is the direction in the sky image's frame.
uniform mat4 u_sky_inverse;
out vec3 v_dir;

void main() {
    vec2 p = vec2(float((gl_VertexID << 1) & 2), float(gl_VertexID & 2)) * 2.0 - 1.0;
    vec4 h = u_sky_inverse * vec4(p, 1.0, 1.0);   // w > 0 and the same at every vertex
    v_dir = h.xyz;
    gl_Position = vec4(p, 1.0, 1.0);
}
