#version 450
// Entry point: writes the normal map and the derivatives B_u, B_v. See bake.glsl.
#define WRITE_NORMALS 1
#define WRITE_DERIVATIVES 1
// variants: READ TEXEL BLOCK SHARED SAMPLED SLOPES
#include "bake.glsl"
