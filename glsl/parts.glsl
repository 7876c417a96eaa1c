// Fields split across storage buffers (bake/integrate/plan.rs, Parts): one storage buffer holds
// at most maxStorageBufferRange bytes (128 MiB on lavapipe, a 4096² complex field), so a larger
// field lives in PARTS buffers (up to four, bound to four consecutive bindings) of
// 2^PART_SHIFT texels each, the last one shorter: texel i is element i & PART_MASK of part
// i >> PART_SHIFT. With PARTS 1 every test below folds away when the pipeline is specialized.
layout(constant_id = 30) const uint PART_SHIFT = 31u;
layout(constant_id = 31) const uint PARTS = 1u;
const uint PART_MASK = (1u << PART_SHIFT) - 1u;

// A field of T in four buffers from binding FIRST, elements NAME0[] … NAME3[].
#define PARTED(T, NAME, QUALIFIER, FIRST)                                            \
    layout(std430, binding = FIRST) QUALIFIER buffer NAME##Part0 { T NAME##0[]; };     \
    layout(std430, binding = FIRST + 1) QUALIFIER buffer NAME##Part1 { T NAME##1[]; }; \
    layout(std430, binding = FIRST + 2) QUALIFIER buffer NAME##Part2 { T NAME##2[]; }; \
    layout(std430, binding = FIRST + 3) QUALIFIER buffer NAME##Part3 { T NAME##3[]; };

// T NAME_at(i): texel i of the field.
#define PARTED_READ(T, NAME)                           \
    T NAME##_at(uint i) {                              \
        uint o = i & PART_MASK, p = i >> PART_SHIFT;   \
        if (PARTS == 1u || p == 0u) { return NAME##0[o]; } \
        if (PARTS == 2u || p == 1u) { return NAME##1[o]; } \
        if (PARTS == 3u || p == 2u) { return NAME##2[o]; } \
        return NAME##3[o];                             \
    }

// NAME_put(i, v): texel i of the field is v.
#define PARTED_WRITE(T, NAME)                                  \
    void NAME##_put(uint i, T v) {                             \
        uint o = i & PART_MASK, p = i >> PART_SHIFT;           \
        if (PARTS == 1u || p == 0u) { NAME##0[o] = v; return; } \
        if (PARTS == 2u || p == 1u) { NAME##1[o] = v; return; } \
        if (PARTS == 3u || p == 2u) { NAME##2[o] = v; return; } \
        NAME##3[o] = v;                                        \
    }
