// Where light i of the pass (include/pass.glsl) comes from at a point P (CONTRACT.md "Lighting"):
// the unit vector L to it, the attenuation 1 / (constant + linear d + quadratic d^2) of point and
// spot lights, and a spot light's cone factor t^exponent. Shared by include/lighting.glsl
// (Blinn/Phong) and include/pbr.glsl.
void light_geometry(int i, vec3 P, out vec3 L, out float atten, out float spot) {
    atten = 1.0;
    spot = 1.0;
    if (u_light_type[i] == 1) {
        L = -u_light_direction[i];
    } else {
        vec3 to_light = u_light_position[i] - P;
        float d = length(to_light);
        L = to_light / d;
        vec3 k = u_light_attenuation[i];
        atten = 1.0 / (k.x + k.y * d + k.z * d * d);
        if (u_light_type[i] == 3) {
            vec3 cone = u_light_cone[i];
            float cos_theta = dot(u_light_direction[i], -L);
            float t = clamp((cos_theta - cone.x) / (cone.y - cone.x), 0.0, 1.0);
            spot = t > 0.0 ? (cone.z > 0.0 ? pow(t, cone.z) : 1.0) : 0.0;
        }
    }
}
