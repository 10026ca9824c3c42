// Distance fog of CONTRACT.md ("Fog"). Needs include/pass.glsl (u_eye and the u_fog_* values).
// d is the distance from the camera position to the shaded point (not the depth).

float fog_visibility(float d) {
    if (u_fog_mode == 1) return clamp((u_fog_a.y - d) / (u_fog_a.y - u_fog_a.x), 0.0, 1.0);
    if (u_fog_mode == 2) return exp(-u_fog_a.z * d);
    if (u_fog_mode == 3) { float x = u_fog_a.z * d; return exp(-x * x); }
    if (u_fog_mode == 4) return 1.0 - clamp(pow(max(d * u_fog_a.w, 0.0), 2.0 * u_fog_b.x), u_fog_b.y, u_fog_b.z);
    return 1.0;
}

// f * C + (1 - f) * fog colour for a point at world position P; C unchanged without fog.
vec3 apply_fog(vec3 C, vec3 P) {
    if (u_fog_mode == 0) return C;
    float f = fog_visibility(length(P - u_eye));
    return f * C + (1.0 - f) * u_fog_color;
}
