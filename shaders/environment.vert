// Environment prefiltering (gpu/environment.py): a full-screen triangle over one cube face or the LUT.
#include "include/fullscreen.glsl"
