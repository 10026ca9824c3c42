// The scene's environment (CONTRACT.md "Physically based shading"): prefiltered cube maps made by
// gpu/environment.py, sampled with world directions turned into the image's frame.
// env_irradiance(N): the cosine-weighted mean radiance about N (E(N)) times the intensity.
// ENVIRONMENT (pbr) adds the specular cube: level i is GGX-prefiltered for roughness i / u_env_lod.
uniform samplerCube u_env_irradiance;
uniform float u_env_intensity;
uniform mat3 u_env_rotation;            // world -> the environment image's frame
#ifdef ENVIRONMENT
uniform samplerCube u_env_specular;
uniform float u_env_lod;                // mip levels - 1
#endif

vec3 env_irradiance(vec3 N) {
    return u_env_intensity * textureLod(u_env_irradiance, u_env_rotation * N, 0.0).rgb;
}

#ifdef ENVIRONMENT
vec3 env_specular(vec3 R, float roughness) {
    return u_env_intensity * textureLod(u_env_specular, u_env_rotation * R, roughness * u_env_lod).rgb;
}
#endif
