#version 450
// Entry point: writes the derivatives B_u, B_v. See bake.glsl.
#define WRITE_NORMALS 0
#define WRITE_DERIVATIVES 1
// variants: READ TEXEL BLOCK SHARED SAMPLED SLOPES
#include "bake.glsl"
