// The unit vector along v, divided by its largest component first (math::flat_normal does the
// same): the length is then in [1, sqrt(3)], so nothing overflows or underflows, whatever v.
// `fallback` where v is zero or not finite.
#ifndef UNIT_GLSL
#define UNIT_GLSL

vec3 unit(vec3 v, vec3 fallback) {
    float m = max(max(abs(v.x), abs(v.y)), abs(v.z));
    if (m == 0.0 || isinf(m) || isnan(m)) {
        return fallback;
    }
    v /= m;
    return v / length(v);
}

#endif
