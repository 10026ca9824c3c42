// Lighting of CONTRACT.md: ambient, directional, point and spot lights; Blinn or Phong specular;
// with ENV_DIFFUSE the environment's diffuse term Md * E(N) (include/env.glsl).
// Needs include/pass.glsl (the lights and the eye) and one of SPECULAR_BLINN / SPECULAR_PHONG defined.
// RECEIVE_SHADOWS (the number of shadow maps): a light with a map (u_light_shadow[i] >= 0) adds
// its diffuse and specular times its shadow visibility (include/shadow.glsl; in shadow: its
// ambient term only). Per vertex (PER_VERTEX, in the vertex shader) those terms go to
// g_shadowed[map] instead, and the fragment shader adds them times the visibility per pixel.
#if defined(RECEIVE_SHADOWS) && !defined(PER_VERTEX)
#include "include/shadow.glsl"
#endif
#if defined(RECEIVE_SHADOWS) && defined(PER_VERTEX)
vec3 g_shadowed[RECEIVE_SHADOWS];
#endif

#ifdef ENV_DIFFUSE
#include "include/env.glsl"
#endif

#include "include/light_geometry.glsl"

uniform vec3 u_mat_specular;
uniform float u_mat_shininess;
uniform vec3 u_mat_emissive;

float specular_power(float x) {
    x = max(x, 0.0);
    if (u_mat_shininess <= 0.0) return 1.0;
    return x > 0.0 ? pow(x, u_mat_shininess) : 0.0;
}

// Sum over lights plus emissive, for a surface point P with unit normal N.
vec3 shade(vec3 P, vec3 N, vec3 Ma, vec3 Md) {
    vec3 V = normalize(u_eye - P);
    vec3 total = u_ambient * Ma;
#ifdef ENV_DIFFUSE
    total += Md * env_irradiance(N);         // the environment's diffuse term Md * E(N)
#endif
#if defined(RECEIVE_SHADOWS) && defined(PER_VERTEX)
    for (int s = 0; s < RECEIVE_SHADOWS; ++s) g_shadowed[s] = vec3(0.0);
#elif defined(RECEIVE_SHADOWS)
    float vis[RECEIVE_SHADOWS];             // once per map, outside the light loop (cheaper on SIMD rasterisers)
    shadow_visibilities(P, N, vis);
#endif
    for (int i = 0; i < u_light_count; ++i) {
        vec3 L;
        float atten, spot;
        light_geometry(i, P, L, atten, spot);
        float ndl = dot(N, L);
        vec3 C = u_light_color[i];
        vec3 diffuse = C * Md * max(ndl, 0.0);
        vec3 specular = vec3(0.0);
        if (ndl > 0.0) {
#if defined(SPECULAR_PHONG)
            vec3 R = reflect(-L, N);
            specular = C * u_mat_specular * specular_power(dot(R, V));
#else
            vec3 H = normalize(L + V);
            specular = C * u_mat_specular * specular_power(dot(N, H));
#endif
        }
#ifdef RECEIVE_SHADOWS
        int s = u_light_shadow[i];
#ifdef PER_VERTEX
        if (s >= 0) {
            g_shadowed[s] = spot * (diffuse + specular) * atten;
            total += u_light_ambient[i] * Ma * atten;
            continue;
        }
#else
        if (s >= 0) spot *= vis[s];
#endif
#endif
        total += (u_light_ambient[i] * Ma + spot * (diffuse + specular)) * atten;
    }
    return total + u_mat_emissive;
}
