// shading: pbr, the glTF 2.0 metallic-roughness model (its Appendix B) exactly as CONTRACT.md
// writes it, per pixel, with every light type's C, attenuation and cone of the Lighting section,
// and light from all around by the split-sum approximation with the Fdez-Aguera multiple-
// scattering term as the Khronos glTF Sample Viewer does it: ambient lights (u_ambient, a uniform
// environment of that radiance) and, with ENVIRONMENT, the scene's prefiltered environment.
// Needs include/pass.glsl; RECEIVE_SHADOWS as in include/lighting.glsl (a shadowed light adds
// its term times its visibility).
#ifdef RECEIVE_SHADOWS
#include "include/shadow.glsl"
#endif
#if defined(ENVIRONMENT)
#include "include/env.glsl"
#endif
#include "include/light_geometry.glsl"

uniform sampler2D u_brdf_lut;           // (N.V, roughness) -> (A, B): F0 * A + B (gpu/environment.py)

const float PBR_PI = 3.14159265358979;

// D = a^2 / (pi ((N.H)^2 (a^2 - 1) + 1)^2)
float pbr_d_ggx(float NoH, float a2) {
    float f = NoH * NoH * (a2 - 1.0) + 1.0;
    return a2 / (PBR_PI * f * f);
}

// Vis = 0.5 / (N.L sqrt((N.V)^2 (1 - a^2) + a^2) + N.V sqrt((N.L)^2 (1 - a^2) + a^2))
float pbr_vis(float NoL, float NoV, float a2) {
    float gv = NoL * sqrt(NoV * NoV * (1.0 - a2) + a2);
    float gl = NoV * sqrt(NoL * NoL * (1.0 - a2) + a2);
    float s = gv + gl;
    return s > 0.0 ? 0.5 / s : 0.0;
}

// f for light from L (N.L > 0), seen from V.
vec3 pbr_brdf(vec3 N, vec3 V, vec3 L, float NoL, vec3 base, float metallic, float roughness) {
    vec3 H = normalize(L + V);
    float NoV = max(dot(N, V), 1e-4);
    float NoH = max(dot(N, H), 0.0);
    float a = roughness * roughness;
    float a2 = a * a;
    float spec = pbr_vis(NoL, NoV, a2) * pbr_d_ggx(NoH, a2);
    float c = 1.0 - abs(dot(V, H));
    float c2 = c * c;
    float fw = c2 * c2 * c;                 // (1 - |V.H|)^5
    vec3 dielectric = mix(base / PBR_PI, vec3(spec), 0.04 + 0.96 * fw);
    vec3 metal = (base + (1.0 - base) * fw) * spec;
    return mix(dielectric, metal, metallic);
}

// Single plus multiple scattering of the split sum (Fdez-Aguera), F0 of the surface; fv = (1 - N.V)^5.
vec3 pbr_ggx_fresnel(vec2 ab, float fv, float roughness, vec3 F0) {
    vec3 Fr = max(vec3(1.0 - roughness), F0) - F0;
    vec3 k_S = F0 + Fr * fv;
    vec3 FssEss = k_S * ab.x + ab.y;
#ifdef PBR_SINGLE_SCATTERING            // tests only: without the energy compensation (fails the furnace)
    return FssEss;
#else
    float Ems = 1.0 - (ab.x + ab.y);
    vec3 F_avg = F0 + (1.0 - F0) / 21.0;
    vec3 FmsEms = Ems * FssEss * F_avg / (1.0 - F_avg * Ems);
    return FssEss + FmsEms;
#endif
}

// The light from all around: ambient lights as a uniform environment, and the environment.
vec3 pbr_ambient(vec3 N, vec3 V, vec3 base, float metallic, float roughness) {
    float NoV = clamp(dot(N, V), 1e-4, 1.0);
    vec2 ab = texture(u_brdf_lut, vec2(NoV, roughness)).rg;
    vec3 diffuse = u_ambient;               // radiance the Lambertian term sees
    vec3 specular = u_ambient;              // radiance the prefiltered lookup gives
#ifdef ENVIRONMENT
    diffuse += env_irradiance(N);
    specular += env_specular(reflect(-V, N), roughness);
#endif
    float c = 1.0 - NoV;
    float c2 = c * c;
    float fv = c2 * c2 * c;
    vec3 dielectric = mix(base * diffuse, specular, pbr_ggx_fresnel(ab, fv, roughness, vec3(0.04)));
    vec3 metal = pbr_ggx_fresnel(ab, fv, roughness, base) * specular;
    return mix(dielectric, metal, metallic);
}

// Sum over the lights of C * att * cone * max(N.L, 0) * f, plus occlusion times the ambient part.
vec3 pbr_shade(vec3 P, vec3 N, vec3 base, float metallic, float roughness, float occlusion) {
    vec3 V = normalize(u_eye - P);
    vec3 total = occlusion * pbr_ambient(N, V, base, metallic, roughness);
#ifdef RECEIVE_SHADOWS
    float vis[RECEIVE_SHADOWS];
    shadow_visibilities(P, N, vis);
#endif
    for (int i = 0; i < u_light_count; ++i) {
        vec3 L;
        float atten, spot;
        light_geometry(i, P, L, atten, spot);
        float k = atten * spot;             // times the shadow visibility below
        float NoL = dot(N, L);
        if (NoL <= 0.0) continue;
#ifdef RECEIVE_SHADOWS
        int s = u_light_shadow[i];
        if (s >= 0) k *= vis[s];
#endif
        total += u_light_color[i] * k * NoL * pbr_brdf(N, V, L, NoL, base, metallic, roughness);
    }
    return total;
}
