// Surface fragment shader: per-pixel Blinn/Phong, per-vertex result, or unlit; texture modulates.

#include "include/pass.glsl"

in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
in vec3 v_color;
#ifdef VERTEX_ALPHA
in float v_alpha;
#endif
#ifdef UV_OTHER
in vec2 v_uv2;
#endif
#ifdef UV_RAW
in vec2 v_uv_raw;
#endif
// which uv set each pbr map reads (glTF texCoord; compile/materials.py OTHER_UV_DEFINES), and a
// map's own texture transform (MAP_TRANSFORMS) applied to that set's untransformed uvs
#ifdef UV2_MR
#define UV_MR_SET v_uv2
#elif defined(XFORM_MR)
#define UV_MR_SET v_uv_raw
#else
#define UV_MR_SET v_uv
#endif
#ifdef XFORM_MR
uniform mat3 u_xform_mr;
#define UV_MR ((u_xform_mr * vec3(UV_MR_SET, 1.0)).xy)
#else
#define UV_MR UV_MR_SET
#endif
#ifdef UV2_NORMAL
#define UV_NORMAL_SET v_uv2
#elif defined(XFORM_NORMAL)
#define UV_NORMAL_SET v_uv_raw
#else
#define UV_NORMAL_SET v_uv
#endif
#ifdef XFORM_NORMAL
uniform mat3 u_xform_normal;
#define UV_NORMAL ((u_xform_normal * vec3(UV_NORMAL_SET, 1.0)).xy)
#else
#define UV_NORMAL UV_NORMAL_SET
#endif
#ifdef UV2_OCCLUSION
#define UV_OCCLUSION_SET v_uv2
#elif defined(XFORM_OCCLUSION)
#define UV_OCCLUSION_SET v_uv_raw
#else
#define UV_OCCLUSION_SET v_uv
#endif
#ifdef XFORM_OCCLUSION
uniform mat3 u_xform_occlusion;
#define UV_OCCLUSION ((u_xform_occlusion * vec3(UV_OCCLUSION_SET, 1.0)).xy)
#else
#define UV_OCCLUSION UV_OCCLUSION_SET
#endif
#ifdef UV2_EMISSIVE
#define UV_EMISSIVE_SET v_uv2
#elif defined(XFORM_EMISSIVE)
#define UV_EMISSIVE_SET v_uv_raw
#else
#define UV_EMISSIVE_SET v_uv
#endif
#ifdef XFORM_EMISSIVE
uniform mat3 u_xform_emissive;
#define UV_EMISSIVE ((u_xform_emissive * vec3(UV_EMISSIVE_SET, 1.0)).xy)
#else
#define UV_EMISSIVE UV_EMISSIVE_SET
#endif

uniform vec3 u_mat_ambient;
uniform vec3 u_mat_diffuse;
#ifdef HAS_TEXTURE
uniform sampler2D u_texture;
#endif
#if defined(TRANSPARENT) || defined(ALPHA_CUTOFF)
uniform float u_opacity;            // alpha = opacity * texture alpha * map_d
#endif
#ifdef ALPHA_CUTOFF
uniform float u_alpha_cutoff;       // fragments with alpha below it are discarded
#endif
#ifdef HAS_ALPHA_MAP
uniform sampler2D u_alpha_map;      // MTL map_d, linear
uniform vec4 u_alpha_weights;       // which of its channels: (0,0,0,1) alpha or the luma weights
#endif

out vec4 f_color;

#if defined(PBR)
#include "include/pbr.glsl"
uniform vec3 u_base_color;
uniform float u_metallic;
uniform float u_roughness;          // clamped to [0.045, 1] (compile/materials.py)
uniform vec3 u_mat_emissive;        // emissive * emissive_strength
#ifdef HAS_MR_MAP
uniform sampler2D u_mr_map;         // linear: G multiplies roughness, B metallic
#endif
#ifdef HAS_NORMAL_MAP
uniform sampler2D u_normal_map;     // tangent space, linear
uniform float u_normal_scale;
in vec4 v_tangent;
#endif
#ifdef HAS_OCCLUSION_MAP
uniform sampler2D u_occlusion_map;  // R
uniform float u_occlusion_strength;
#endif
#ifdef HAS_EMISSIVE_MAP
uniform sampler2D u_emissive_map;   // sRGB
#endif
#ifdef HAS_ROUGHNESS_MAP
uniform sampler2D u_roughness_map;  // MTL map_Pr, linear: R multiplies roughness
#endif
#ifdef HAS_METALLIC_MAP
uniform sampler2D u_metallic_map;   // MTL map_Pm, linear: R multiplies metallic
#endif
#elif !defined(PER_VERTEX) && !defined(UNLIT)
#include "include/lighting.glsl"
#endif
#include "include/fog.glsl"
#if defined(PER_VERTEX) && defined(RECEIVE_SHADOWS)
in vec3 v_shadowed[RECEIVE_SHADOWS];    // lit.vert: the shadowed lights' terms, shadowed here per pixel
#include "include/shadow.glsl"
#endif

void main() {
#ifdef POINTS
    vec2 pc = gl_PointCoord * 2.0 - 1.0;   // round points: drop the square's corners
    if (dot(pc, pc) > 1.0) discard;
#endif
#ifdef HAS_TEXTURE
    vec3 tex = texture(u_texture, v_uv).rgb;
#else
    vec3 tex = vec3(1.0);
#endif
#ifdef UNLIT_IF_NO_NORMAL
    vec3 unlit_tex = tex;
#endif
#if defined(TRANSPARENT) || defined(ALPHA_CUTOFF)
    float alpha = u_opacity;
#ifdef HAS_TEXTURE
    alpha *= texture(u_texture, v_uv).a;
#endif
#ifdef VERTEX_ALPHA
    alpha *= v_alpha;
#endif
#ifdef HAS_ALPHA_MAP
    alpha *= dot(texture(u_alpha_map, v_uv), u_alpha_weights);
#endif
#ifdef ALPHA_CUTOFF
    if (alpha < u_alpha_cutoff) discard;
#endif
#endif
#if defined(PBR)
    vec3 N = normalize(v_normal);
#ifdef HAS_NORMAL_MAP
    // MikkTSpace: bitangent = w * cross(normal, tangent); the world vectors are normalised per
    // pixel (a scaled model matrix stretches them), as the glTF Sample Viewer does; the map's
    // (x, y) scaled by normal_scale. Back faces flip all three.
    vec3 Ng = normalize(v_normal);
    vec3 T = normalize(v_tangent.xyz - Ng * dot(Ng, v_tangent.xyz));
    vec3 B = v_tangent.w * cross(Ng, T);
    if (!gl_FrontFacing) { T = -T; B = -B; Ng = -Ng; }
    vec3 tn = texture(u_normal_map, UV_NORMAL).rgb * 2.0 - 1.0;
    tn.xy *= u_normal_scale;
    N = normalize(tn.x * T + tn.y * B + tn.z * Ng);
#else
    if (!gl_FrontFacing) N = -N;
#endif
    float roughness = u_roughness;
    float metallic = u_metallic;
#ifdef HAS_MR_MAP
    vec4 mr = texture(u_mr_map, UV_MR);
    roughness *= mr.g;
    metallic *= mr.b;
#endif
#ifdef HAS_ROUGHNESS_MAP
    roughness *= texture(u_roughness_map, v_uv).r;
#endif
#ifdef HAS_METALLIC_MAP
    metallic *= texture(u_metallic_map, v_uv).r;
#endif
    roughness = clamp(roughness, 0.045, 1.0);
    float occlusion = 1.0;
#ifdef HAS_OCCLUSION_MAP
    occlusion = 1.0 + u_occlusion_strength * (texture(u_occlusion_map, UV_OCCLUSION).r - 1.0);
#endif
    vec3 emissive = u_mat_emissive;
#ifdef HAS_EMISSIVE_MAP
    emissive *= texture(u_emissive_map, UV_EMISSIVE).rgb;
#endif
    vec3 color = pbr_shade(v_world, N, u_base_color * v_color * tex, metallic, roughness, occlusion) + emissive;
    tex = vec3(1.0);                    // the base colour already holds it; emissive is not textured by it
#elif defined(UNLIT)
    vec3 color = u_mat_diffuse * v_color;
#elif defined(PER_VERTEX)
    vec3 color = v_color;
#ifdef RECEIVE_SHADOWS
    vec3 Ns = gl_FrontFacing ? normalize(v_normal) : -normalize(v_normal);
    color += shadow_visibility_of(0, v_world, Ns) * v_shadowed[0];
#if RECEIVE_SHADOWS > 1
    color += shadow_visibility_of(1, v_world, Ns) * v_shadowed[1];
#endif
#if RECEIVE_SHADOWS > 2
    color += shadow_visibility_of(2, v_world, Ns) * v_shadowed[2];
#endif
#if RECEIVE_SHADOWS > 3
    color += shadow_visibility_of(3, v_world, Ns) * v_shadowed[3];
#endif
#endif
#else
    vec3 N = normalize(v_normal);
    if (!gl_FrontFacing) N = -N;
    vec3 color = shade(v_world, N, u_mat_ambient * v_color, u_mat_diffuse * v_color);
#endif
#ifdef UNLIT_IF_NO_NORMAL
    if (dot(v_normal, v_normal) < 1e-12) {     // points and lines without normals: their colour, unlit
#if defined(PBR)
        color = u_base_color * v_color * unlit_tex;
#else
        color = u_mat_diffuse * v_color * unlit_tex;
#endif
        tex = vec3(1.0);
    }
#endif
#ifdef TRANSPARENT
    f_color = vec4(apply_fog(color * tex, v_world), alpha);   // blended: a * C + (1 - a) * behind
#else
    f_color = vec4(apply_fog(color * tex, v_world), 1.0);
#endif
}
