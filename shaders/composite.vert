// Full-screen triangle over the viewport for compositing a target into a rectangle.
#include "include/fullscreen.glsl"
