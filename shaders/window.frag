// ggl watch --window: the frame as it is (already encoded to 8 bits by the renderer).
uniform sampler2D u_frame;
in vec2 v_uv;
out vec4 f_color;
void main() { f_color = vec4(texture(u_frame, v_uv).rgb, 1.0); }
