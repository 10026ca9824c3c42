// Full-screen triangle for the output encode pass.
#include "include/fullscreen.glsl"
