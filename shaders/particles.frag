// Particles: the quad's colour times its sprite (HAS_SPRITE: the image's linear RGBA; else a
// soft round dot, alpha (1 - r^2)^2 at distance r from the centre in half-quad units, nothing
// past r = 1), fogged with the centre's visibility f. Alpha systems blend f * C + (1 - f) * fog
// colour over what is behind (CONTRACT.md "Fog"); additive ones (ADDITIVE) add f * C: the fog
// between the camera and a light it does not emit itself only dims it (the fog colour is already
// in what is behind), as Unity's additive particle shaders do.

#include "include/pass.glsl"

in vec2 v_uv;
in vec4 v_color;
in float v_fog;

#ifdef HAS_SPRITE
uniform sampler2D u_sprite;
#endif

out vec4 f_color;

void main() {
    vec4 c = v_color;
#ifdef HAS_SPRITE
    c *= texture(u_sprite, v_uv);
#else
    vec2 p = 2.0 * v_uv - 1.0;
    float s = 1.0 - dot(p, p);
    if (s <= 0.0) discard;
    c.a *= s * s;
#endif
    vec3 rgb = v_fog * c.rgb;
#ifndef ADDITIVE
    if (u_fog_mode != 0) rgb += (1.0 - v_fog) * u_fog_color;
#endif
    f_color = vec4(rgb, c.a);
}
