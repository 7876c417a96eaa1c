#version 450
// Entry point: writes the normal map. See bake.glsl.
#define WRITE_NORMALS 1
#define WRITE_DERIVATIVES 0
// variants: READ TEXEL BLOCK SHARED SAMPLED SLOPES
#include "bake.glsl"
