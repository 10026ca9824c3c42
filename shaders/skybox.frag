// Skybox: the sky image's linear colour for the pixel's view direction, unlit (the texture is
// sRGB, decoded by the GL); fogged as if at distance u_far when the scene's fog has sky: true
// (FOG_SKY). A cube map is sampled with the direction; an equirect (EQUIRECT) at the
// contract's u = 0.5 + atan2(d.x, -d.z) / 2pi, v = 0.5 - asin(d.y) / pi.

#include "include/pass.glsl"
#include "include/fog.glsl"

in vec3 v_dir;
#ifdef EQUIRECT
uniform sampler2D u_sky;
#else
uniform samplerCube u_sky;
#endif
#ifdef FOG_SKY
uniform float u_far;
#endif
#ifdef SKY_SCALE
uniform float u_sky_scale;          // environment.intensity, where the environment image is the sky
#endif

out vec4 f_color;

const float PI = 3.14159265358979;

#ifdef EQUIRECT
// The level of detail from the gradients of (u, v), made safe at the seams: u jumps by 1 where
// atan2 wraps (straight behind, +Z) and by up to 1/2 across a pole; the texture repeats in u,
// so the true step is the jump minus the nearest whole turn. And a row of the image spans a
// circle of latitude only cos(latitude) times as long as the equator: near a pole a pixel
// crosses many texels of a row that all show almost the same point, so the u step is scaled by
// cos(latitude) (its true size on the sphere), else the poles would blur into a dot.
vec2 sky_gradient(vec2 duv, float cos_lat) {
    return vec2((duv.x - floor(duv.x + 0.5)) * cos_lat, duv.y);
}

vec3 sky_color(vec3 d) {
    float horizontal = length(d.xz);
    float u = horizontal > 0.0 ? 0.5 + atan(d.x, -d.z) / (2.0 * PI) : 0.5;
    float v = 0.5 - asin(clamp(d.y, -1.0, 1.0)) / PI;
    vec2 uv = vec2(u, v);
    return textureGrad(u_sky, uv, sky_gradient(dFdx(uv), horizontal), sky_gradient(dFdy(uv), horizontal)).rgb;
}
#else
vec3 sky_color(vec3 d) {
    return texture(u_sky, d).rgb;
}
#endif

void main() {
    vec3 c = sky_color(normalize(v_dir));
#ifdef SKY_SCALE
    c *= u_sky_scale;
#endif
#ifdef FOG_SKY
    float f = fog_visibility(u_far);
    if (u_fog_mode != 0) c = f * c + (1.0 - f) * u_fog_color;
#endif
    f_color = vec4(c, 1.0);
}
