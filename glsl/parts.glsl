// Fields split across storage buffers (bake/integrate/plan.rs, Parts): one storage buffer holds
// at most maxStorageBufferRange bytes (128 MiB on lavapipe, a 4096² complex field), so a larger
// field lives in up to four buffers (bound to four consecutive bindings) of 2^PART_SHIFT texels
// each, the last one shorter: texel i is element i & PART_MASK of part i >> PART_SHIFT. Each
// field's part count is a specialization constant of its shader; with 1 every test below folds
// away (lavapipe runs every arm of a branch its lanes do not all skip, so four parts cost four
// masked loads an access).
layout(constant_id = 30) const uint PART_SHIFT = 31u;
const uint PART_MASK = (1u << PART_SHIFT) - 1u;

// A field of T in four buffers from binding FIRST, elements NAME0[] … NAME3[].
#define PARTED(T, NAME, QUALIFIER, FIRST)                                            \
    layout(std430, binding = FIRST) QUALIFIER buffer NAME##Part0 { T NAME##0[]; };     \
    layout(std430, binding = FIRST + 1) QUALIFIER buffer NAME##Part1 { T NAME##1[]; }; \
    layout(std430, binding = FIRST + 2) QUALIFIER buffer NAME##Part2 { T NAME##2[]; }; \
    layout(std430, binding = FIRST + 3) QUALIFIER buffer NAME##Part3 { T NAME##3[]; };

// T NAME_at(i): texel i of the field of COUNT parts.
#define PARTED_READ(T, NAME, COUNT)                        \
    T NAME##_at(uint i) {                                  \
        uint o = i & PART_MASK, p = i >> PART_SHIFT;       \
        if (COUNT == 1u || p == 0u) { return NAME##0[o]; } \
        if (COUNT == 2u || p == 1u) { return NAME##1[o]; } \
        if (COUNT == 3u || p == 2u) { return NAME##2[o]; } \
        return NAME##3[o];                                 \
    }

// NAME_put(i, v): texel i of the field of COUNT parts is v.
#define PARTED_WRITE(T, NAME, COUNT)                               \
    void NAME##_put(uint i, T v) {                                 \
        uint o = i & PART_MASK, p = i >> PART_SHIFT;               \
        if (COUNT == 1u || p == 0u) { NAME##0[o] = v; return; }    \
        if (COUNT == 2u || p == 1u) { NAME##1[o] = v; return; }    \
        if (COUNT == 3u || p == 2u) { NAME##2[o] = v; return; }    \
        NAME##3[o] = v;                                            \
    }
