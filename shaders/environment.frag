// Environment prefiltering, run once per environment (gpu/environment.py), one mode per program:
//   FACE       the source (an equirect 2D texture, SOURCE_EQUIRECT, or a cube) resampled onto cube
//              face u_face: the base radiance cube.
//   PREFILTER  cube face u_face of the GGX-prefiltered specular cube for u_roughness, by GGX
//              importance sampling of the base cube with filtered importance sampling (the sample's
//              source level from its pdf), weighted by N.L, as the Khronos glTF Sample Viewer does.
//   LUT        the split-sum BRDF table: (A, B) at (N.V, roughness) = texel centres, the
//              height-correlated Smith visibility, GGX importance sampling (the Sample Viewer's).
// A face texel at v_uv = (s, t) looks along the GL cube-map direction of that face (the GL
// specification's face table), t following the rows from the first row uploaded.
in vec2 v_uv;
out vec4 f_color;

const float PI = 3.14159265358979;

uniform int u_face;

vec3 face_direction(int face, vec2 st) {
    float sc = st.x * 2.0 - 1.0;
    float tc = st.y * 2.0 - 1.0;
    vec3 d;
    if (face == 0) d = vec3(1.0, -tc, -sc);
    else if (face == 1) d = vec3(-1.0, -tc, sc);
    else if (face == 2) d = vec3(sc, 1.0, tc);
    else if (face == 3) d = vec3(sc, -1.0, -tc);
    else if (face == 4) d = vec3(sc, -tc, 1.0);
    else d = vec3(-sc, -tc, -1.0);
    return normalize(d);
}

float radical_inverse(uint bits) {
    bits = (bits << 16u) | (bits >> 16u);
    bits = ((bits & 0x55555555u) << 1u) | ((bits & 0xAAAAAAAAu) >> 1u);
    bits = ((bits & 0x33333333u) << 2u) | ((bits & 0xCCCCCCCCu) >> 2u);
    bits = ((bits & 0x0F0F0F0Fu) << 4u) | ((bits & 0xF0F0F0F0u) >> 4u);
    bits = ((bits & 0x00FF00FFu) << 8u) | ((bits & 0xFF00FF00u) >> 8u);
    return float(bits) * 2.3283064365386963e-10;
}

float d_ggx(float NoH, float alpha) {
    float a2 = alpha * alpha;
    float f = NoH * NoH * (a2 - 1.0) + 1.0;
    return a2 / (PI * f * f);
}

// Sample i of n: the half vector about +Z (xyz) and its pdf for V = N (w).
vec4 ggx_sample(int i, int n, float roughness) {
    float alpha = roughness * roughness;
    vec2 xi = vec2(float(i) / float(n), radical_inverse(uint(i)));
    float cos_t = clamp(sqrt((1.0 - xi.y) / (1.0 + (alpha * alpha - 1.0) * xi.y)), 0.0, 1.0);
    float sin_t = sqrt(1.0 - cos_t * cos_t);
    float phi = 2.0 * PI * xi.x;
    return vec4(sin_t * cos(phi), sin_t * sin(phi), cos_t, d_ggx(cos_t, alpha) / 4.0);
}

mat3 basis(vec3 N) {
    vec3 up = abs(N.z) < 0.999 ? vec3(0.0, 0.0, 1.0) : vec3(1.0, 0.0, 0.0);
    vec3 T = normalize(cross(up, N));
    return mat3(T, cross(N, T), N);
}

#if defined(FACE)
uniform float u_source_lod;
#ifdef SOURCE_EQUIRECT
uniform sampler2D u_source;
vec3 source(vec3 d) {
    float u = length(d.xz) > 0.0 ? 0.5 + atan(d.x, -d.z) / (2.0 * PI) : 0.5;
    float v = 0.5 - asin(clamp(d.y, -1.0, 1.0)) / PI;
    return textureLod(u_source, vec2(u, v), u_source_lod).rgb;
}
#else
uniform samplerCube u_source;
vec3 source(vec3 d) {
    return textureLod(u_source, d, u_source_lod).rgb;
}
#endif
void main() {
    f_color = vec4(source(face_direction(u_face, v_uv)), 1.0);
}

#elif defined(PREFILTER)
uniform samplerCube u_source;       // the base radiance cube, mipmapped
uniform float u_roughness;
uniform int u_samples;
uniform float u_source_size;        // its face size
uniform float u_lod_floor;          // log2(base size / this level's size)
uniform float u_lod_max;
void main() {
    vec3 N = face_direction(u_face, v_uv);
    if (u_roughness <= 0.0) {
        f_color = vec4(textureLod(u_source, N, u_lod_floor).rgb, 1.0);
        return;
    }
    mat3 tbn = basis(N);
    vec3 color = vec3(0.0);
    float weight = 0.0;
    for (int i = 0; i < u_samples; ++i) {
        vec4 h = ggx_sample(i, u_samples, u_roughness);
        vec3 H = tbn * h.xyz;
        vec3 L = normalize(reflect(-N, H));
        float NoL = dot(N, L);
        if (NoL > 0.0) {
            float lod = 0.5 * log2(6.0 * u_source_size * u_source_size / (float(u_samples) * h.w));
            lod = clamp(lod, u_lod_floor, u_lod_max);
            color += textureLod(u_source, L, lod).rgb * NoL;
            weight += NoL;
        }
    }
    f_color = vec4(weight > 0.0 ? color / weight : color, 1.0);
}

#elif defined(LUT)
uniform int u_samples;
float vis_correlated(float NoL, float NoV, float alpha) {
    float a2 = alpha * alpha;
    float gv = NoL * sqrt(NoV * NoV * (1.0 - a2) + a2);
    float gl = NoV * sqrt(NoL * NoL * (1.0 - a2) + a2);
    float s = gv + gl;
    return s > 0.0 ? 0.5 / s : 0.0;
}
void main() {
    float NoV = v_uv.x;
    float roughness = v_uv.y;
    float alpha = roughness * roughness;
    vec3 V = vec3(sqrt(1.0 - NoV * NoV), 0.0, NoV);
    float A = 0.0;
    float B = 0.0;
    for (int i = 0; i < u_samples; ++i) {
        vec4 h = ggx_sample(i, u_samples, roughness);
        vec3 H = h.xyz;
        vec3 L = normalize(reflect(-V, H));
        float NoL = clamp(L.z, 0.0, 1.0);
        float NoH = clamp(H.z, 0.0, 1.0);
        float VoH = clamp(dot(V, H), 0.0, 1.0);
        if (NoL > 0.0) {
            float v_pdf = vis_correlated(NoL, NoV, alpha) * VoH * NoL / NoH;
            float fc = pow(1.0 - VoH, 5.0);
            A += (1.0 - fc) * v_pdf;
            B += fc * v_pdf;
        }
    }
    f_color = vec4(4.0 * A / float(u_samples), 4.0 * B / float(u_samples), 0.0, 1.0);
}
#endif
