/*
 * ember's C shim over Intel Embree 3 and 4, part 2: ray queries — single
 * rays, batches (a loop, Embree 3 streams, 4/8/16-wide packets) and the
 * native loops that measure the Rust API's overhead; see shim.h for the
 * contract and shim.c for the device and scene.
 */
#include "shim_internal.h"

/* ------------------------------------------------------ query contexts */

/* Everything a query needs besides the rays, for one call. */
typedef struct {
#if RTC_VERSION_MAJOR >= 4
    struct RTCIntersectArguments iargs;
    struct RTCOccludedArguments oargs;
#else
    struct RTCIntersectContext ctx;
#endif
} query_args;

static inline void query_args_init(query_args *q, uint32_t flags) {
#if RTC_VERSION_MAJOR >= 4
    rtcInitIntersectArguments(&q->iargs);
    rtcInitOccludedArguments(&q->oargs);
    if (flags & EMBER_RTC_COHERENT) {
        q->iargs.flags = RTC_RAY_QUERY_FLAG_COHERENT;
        q->oargs.flags = RTC_RAY_QUERY_FLAG_COHERENT;
    }
#else
    rtcInitIntersectContext(&q->ctx);
    if (flags & EMBER_RTC_COHERENT) {
        q->ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    }
#endif
}

#if RTC_VERSION_MAJOR >= 4
#define EMBER_INTERSECT(W, valid, scene, rh, q) \
    rtcIntersect##W(valid, scene, rh, &(q)->iargs)
#define EMBER_OCCLUDED(W, valid, scene, r, q) \
    rtcOccluded##W(valid, scene, r, &(q)->oargs)
#define EMBER_INTERSECT1(scene, rh, q) rtcIntersect1(scene, rh, &(q)->iargs)
#define EMBER_OCCLUDED1(scene, r, q) rtcOccluded1(scene, r, &(q)->oargs)
#else
#define EMBER_INTERSECT(W, valid, scene, rh, q) \
    rtcIntersect##W(valid, scene, &(q)->ctx, rh)
#define EMBER_OCCLUDED(W, valid, scene, r, q) \
    rtcOccluded##W(valid, scene, &(q)->ctx, r)
#define EMBER_INTERSECT1(scene, rh, q) rtcIntersect1(scene, &(q)->ctx, rh)
#define EMBER_OCCLUDED1(scene, r, q) rtcOccluded1(scene, &(q)->ctx, r)
#endif

/* ------------------------------------------------- single-ray helpers */

/*
 * Embree reads `org_x..tnear` and `dir_x..time` of a single ray with one
 * 16-byte load each, and recommends writing each with one 16-byte store
 * (Embree API, "Performance Recommendations": store-to-load forwarding
 * fails when a load spans several smaller stores, and the load then waits
 * until the stores reach the cache). The ray we read was usually written
 * field by field by Rust just before the call, so we read it field by
 * field too (a 16-byte load of it would stall the same way) and store
 * both blocks whole.
 */
static inline void load_ray(struct RTCRay *r, const ember_rtc_ray *in,
                            uint32_t mask) {
#if EMBER_HAVE_MXCSR /* x86: <xmmintrin.h> is included (shim_internal.h) */
    /* volatile: keeps the compiler from merging the four reads into one
     * 16-byte load. */
    const volatile ember_rtc_ray *v = in;
    _mm_storeu_ps(&r->org_x, _mm_setr_ps(v->org_x, v->org_y, v->org_z, v->tnear));
    _mm_storeu_ps(&r->dir_x, _mm_setr_ps(v->dir_x, v->dir_y, v->dir_z, 0.0f));
#else
    r->org_x = in->org_x;
    r->org_y = in->org_y;
    r->org_z = in->org_z;
    r->tnear = in->tnear;
    r->dir_x = in->dir_x;
    r->dir_y = in->dir_y;
    r->dir_z = in->dir_z;
    r->time = 0.0f;
#endif
    r->tfar = in->tfar;
    r->mask = mask;
    r->id = 0;
    r->flags = 0;
}

static inline void load_rayhit(struct RTCRayHit *rh, const ember_rtc_ray *in,
                               uint32_t mask) {
    load_ray(&rh->ray, in, mask);
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.primID = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

static inline void write_miss(ember_rtc_hit *out) {
    out->t = INFINITY;
    out->u = 0.0f;
    out->v = 0.0f;
    out->ng_x = 0.0f;
    out->ng_y = 0.0f;
    out->ng_z = 0.0f;
    out->geom_id = RTC_INVALID_GEOMETRY_ID;
    out->prim_id = RTC_INVALID_GEOMETRY_ID;
}

static inline void store_hit(ember_rtc_hit *out, const struct RTCRayHit *rh) {
    if (rh->hit.geomID == RTC_INVALID_GEOMETRY_ID) {
        write_miss(out);
        return;
    }
    out->t = rh->ray.tfar;
    out->u = rh->hit.u;
    out->v = rh->hit.v;
    out->ng_x = rh->hit.Ng_x;
    out->ng_y = rh->hit.Ng_y;
    out->ng_z = rh->hit.Ng_z;
    out->geom_id = rh->hit.geomID;
    out->prim_id = rh->hit.primID;
}

static inline void intersect_one(RTCScene scene, query_args *q,
                                 const ember_rtc_ray *ray, uint32_t mask,
                                 ember_rtc_hit *hit) {
    padded_rayhit p;
    load_rayhit(&p.rh, ray, mask);
    EMBER_INTERSECT1(scene, &p.rh, q);
    store_hit(hit, &p.rh);
}

static inline bool occluded_one(RTCScene scene, query_args *q,
                                const ember_rtc_ray *ray) {
    struct RTCRay r;
    load_ray(&r, ray, 0xFFFFFFFFu);
    EMBER_OCCLUDED1(scene, &r, q);
    /* Embree sets tfar to -inf when something was hit. */
    return r.tfar == -INFINITY;
}

void ember_rtc_intersect1(const ember_rtc_scene *s, const ember_rtc_ray *ray,
                          ember_rtc_hit *hit) {
    query_args q;
    query_args_init(&q, 0);
    mxcsr_guard g = mxcsr_enter(1);
    intersect_one(s->rtc, &q, ray, 0xFFFFFFFFu, hit);
    mxcsr_leave(g);
}

void ember_rtc_intersect1_masked(const ember_rtc_scene *s,
                                 const ember_rtc_ray *ray, uint32_t mask,
                                 ember_rtc_hit *hit) {
    query_args q;
    query_args_init(&q, 0);
    mxcsr_guard g = mxcsr_enter(1);
    intersect_one(s->rtc, &q, ray, mask, hit);
    mxcsr_leave(g);
}

bool ember_rtc_occluded1(const ember_rtc_scene *s, const ember_rtc_ray *ray) {
    query_args q;
    query_args_init(&q, 0);
    mxcsr_guard g = mxcsr_enter(1);
    bool hit = occluded_one(s->rtc, &q, ray);
    mxcsr_leave(g);
    return hit;
}

uint32_t ember_rtc_mxcsr_while_tracing(const ember_rtc_scene *s,
                                       const ember_rtc_ray *ray) {
    query_args q;
    query_args_init(&q, 0);
    ember_rtc_hit hit;
    mxcsr_guard g = mxcsr_enter(1);
    uint32_t seen = ember_rtc_read_mxcsr();
    intersect_one(s->rtc, &q, ray, 0xFFFFFFFFu, &hit);
    mxcsr_leave(g);
    return seen;
}

/* -------------------------------------------------------- batch paths */

static void intersect_loop(RTCScene scene, query_args *q,
                           const ember_rtc_ray *rays, ember_rtc_hit *hits,
                           size_t n, int per_query) {
    for (size_t i = 0; i < n; ++i) {
        mxcsr_guard g = mxcsr_enter(per_query);
        intersect_one(scene, q, &rays[i], 0xFFFFFFFFu, &hits[i]);
        mxcsr_leave(g);
    }
}

static void occluded_loop(RTCScene scene, query_args *q,
                          const ember_rtc_ray *rays, bool *occluded, size_t n,
                          int per_query) {
    for (size_t i = 0; i < n; ++i) {
        mxcsr_guard g = mxcsr_enter(per_query);
        occluded[i] = occluded_one(scene, q, &rays[i]);
        mxcsr_leave(g);
    }
}

#if RTC_VERSION_MAJOR < 4
/* Rays per rtcIntersect1M call: large enough for Embree to sort rays into
 * coherent packets, small enough to stay in L1/L2 (64 x 80 bytes). */
#define EMBER_STREAM_CHUNK 64

static void intersect_stream(RTCScene scene, query_args *q,
                             const ember_rtc_ray *rays, ember_rtc_hit *hits,
                             size_t n, int per_query) {
    struct RTCRayHit buf[EMBER_STREAM_CHUNK];
    for (size_t base = 0; base < n; base += EMBER_STREAM_CHUNK) {
        size_t m = n - base < EMBER_STREAM_CHUNK ? n - base : EMBER_STREAM_CHUNK;
        for (size_t i = 0; i < m; ++i) {
            load_rayhit(&buf[i], &rays[base + i], 0xFFFFFFFFu);
            buf[i].ray.id = (unsigned int)i;
        }
        mxcsr_guard g = mxcsr_enter(per_query);
        rtcIntersect1M(scene, &q->ctx, buf, (unsigned int)m,
                       sizeof(struct RTCRayHit));
        mxcsr_leave(g);
        for (size_t i = 0; i < m; ++i) {
            store_hit(&hits[base + i], &buf[i]);
        }
    }
}

static void occluded_stream(RTCScene scene, query_args *q,
                            const ember_rtc_ray *rays, bool *occluded,
                            size_t n, int per_query) {
    struct RTCRay buf[EMBER_STREAM_CHUNK];
    for (size_t base = 0; base < n; base += EMBER_STREAM_CHUNK) {
        size_t m = n - base < EMBER_STREAM_CHUNK ? n - base : EMBER_STREAM_CHUNK;
        for (size_t i = 0; i < m; ++i) {
            load_ray(&buf[i], &rays[base + i], 0xFFFFFFFFu);
            buf[i].id = (unsigned int)i;
        }
        mxcsr_guard g = mxcsr_enter(per_query);
        rtcOccluded1M(scene, &q->ctx, buf, (unsigned int)m,
                      sizeof(struct RTCRay));
        mxcsr_leave(g);
        for (size_t i = 0; i < m; ++i) {
            occluded[base + i] = buf[i].tfar == -INFINITY;
        }
    }
}
#endif

/*
 * Packets of W rays in Embree's SoA layout. The packet calls take any rays:
 * a lane whose ray fails `Ray::is_valid` (restated below) is masked off in
 * `valid`, as are the lanes past the end of the input, and such a lane
 * holds a fixed valid ray (`dummy_ray`), so even masked arithmetic only
 * ever sees a valid ray. Embree leaves masked lanes alone, so their hit
 * stays a miss (geomID ~0) and their occlusion flag false (tfar 0).
 *
 * The conversion is most of the shim's cost per ray, so it does only what
 * changes from packet to packet:
 *  - fields ember never varies (time, mask, id, flags) are written once per
 *    call: Embree only reads them (a closest-hit query writes `tfar` and the
 *    hit, an occlusion query sets `tfar` to -inf; Embree API,
 *    rtcIntersect1/rtcOccluded1);
 *  - with SSE2 (every x86-64 CPU), four rays at a time become four lanes
 *    with two 4x4 transposes (16-byte loads of `org|tnear` and `dir|tfar`,
 *    16-byte stores of the lanes), checked for validity on the lanes, and
 *    four hits go back the same way, the misses selected by a mask;
 *    occlusion flags are four compares packed into four bytes. Scalar code
 *    handles the tail of a partial packet and targets without SSE2, with
 *    the same results bit for bit.
 */
#if defined(__SSE2__)
#include <emmintrin.h>
#define EMBER_HAVE_SSE2 1
#else
#define EMBER_HAVE_SSE2 0
#endif

/*
 * The packet loops are compiled twice, for baseline x86-64 and for AVX2,
 * and the loader picks one by CPU (GCC/Clang `target_clones`, a glibc
 * ifunc): the same SSE intrinsics with VEX's three-operand encoding need
 * none of the register copies of two-operand SSE (callgrind, Cornell, 8-wide
 * packets: 59 instructions a sample fewer, a fifth of the conversion).
 * Embree dispatches its own kernels independently.
 */
#if EMBER_HAVE_SSE2 && defined(__x86_64__) && defined(__ELF__) &&              \
    defined(__GLIBC__) && defined(__has_attribute)
#if __has_attribute(target_clones)
#define EMBER_CLONES __attribute__((target_clones("avx2", "default")))
#endif
#endif
#ifndef EMBER_CLONES
#define EMBER_CLONES
#endif
/* What the packet loops call, inlined into each clone. */
#if defined(__GNUC__)
#define EMBER_INLINE static inline __attribute__((always_inline))
#else
#define EMBER_INLINE static inline
#endif

/* Lanes per transpose step. */
#define EMBER_LANES4 4

/*
 * `Ray::is_valid` (src/geometry/ray.rs) on the bit patterns, the same
 * integer formulation: every origin and direction coordinate of magnitude
 * at most EMBER_MAX_COORDINATE (Embree's FLT_LARGE, `Ray::MAX_COORDINATE`), tnear
 * finite, tfar not NaN, neither negative (-0 is not), tnear <= tfar, and a
 * non-zero direction. tests/embree_batch.rs checks every invalid kind in
 * every lane against the single-ray path, which filters in Rust.
 */
#define EMBER_MAX_COORDINATE 1.844e18f
#define EMBER_ABS_BITS 0x7fffffffu
#define EMBER_INF_BITS 0x7f800000u

static inline uint32_t float_bits(float x) {
    uint32_t b;
    memcpy(&b, &x, sizeof b);
    return b;
}

EMBER_INLINE int ray_is_valid(const ember_rtc_ray *r) {
    const float f[8] = {r->org_x, r->org_y, r->org_z, r->tnear,
                        r->dir_x, r->dir_y, r->dir_z, r->tfar};
    uint32_t a[8];
    for (int k = 0; k < 8; ++k) {
        a[k] = float_bits(f[k]) & EMBER_ABS_BITS;
    }
    uint32_t bad = (a[3] >= EMBER_INF_BITS) | (a[7] > EMBER_INF_BITS);
    for (int k = 0; k < 7; ++k) {
        bad |= k != 3 && a[k] > float_bits(EMBER_MAX_COORDINATE);
    }
    bad |= (a[4] | a[5] | a[6]) == 0;
    bad |= (float_bits(r->tnear) >> 31) & (a[3] != 0);
    bad |= (float_bits(r->tfar) >> 31) & (a[7] != 0);
    bad |= a[3] > a[7];
    return !bad;
}

/* What a masked lane holds: valid, and tfar 0 is not an occlusion. */
static const ember_rtc_ray dummy_ray = {0.0f, 0.0f, 0.0f, 0.0f,
                                        0.0f, 0.0f, 1.0f, 0.0f};

#if EMBER_HAVE_SSE2
/* The flags of four occlusion queries (tfar = -inf: something was hit) as
 * four C bools. Bit k of the compare mask moves to bit 0 of byte k: the
 * product by 1 + 2^7 + 2^14 + 2^21 puts copies of bits 0..3 at 0..3,
 * 7..10, 14..17 and 21..24, which never overlap, so no carry disturbs
 * bits 0, 8, 16 and 24. */
EMBER_INLINE void store_occluded4(bool *out, const float *tfar) {
    __m128 hit = _mm_cmpeq_ps(_mm_load_ps(tfar), _mm_set1_ps(-INFINITY));
    uint32_t bits = (uint32_t)_mm_movemask_ps(hit);
    uint32_t bytes = (bits * 0x204081u) & 0x01010101u;
    memcpy(out, &bytes, sizeof bytes);
}
#else
EMBER_INLINE void store_occluded4(bool *out, const float *tfar) {
    (void)out, (void)tfar;
}
#endif

#define EMBER_DEFINE_PACKETS(W)                                                \
    typedef struct {                                                           \
        struct RTCRayHit##W rh;                                                \
        unsigned char slack[EMBER_SLACK_BYTES];                                \
    } padded_rayhit##W;                                                        \
                                                                               \
    /* Once per call: the fields Embree only reads and ember never varies. */ \
    EMBER_INLINE void init_packet##W(struct RTCRay##W *r) {                  \
        for (size_t i = 0; i < W; ++i) {                                       \
            r->time[i] = 0.0f;                                                 \
            r->mask[i] = 0xFFFFFFFFu;                                          \
            r->id[i] = (unsigned int)i;                                        \
            r->flags[i] = 0;                                                   \
        }                                                                      \
    }                                                                          \
                                                                               \
    /* Lane i from one ray. */                                                 \
    EMBER_INLINE void load_lane##W(struct RTCRay##W *r, size_t i,            \
                                    const ember_rtc_ray *in) {                 \
        r->org_x[i] = in->org_x;                                               \
        r->org_y[i] = in->org_y;                                               \
        r->org_z[i] = in->org_z;                                               \
        r->tnear[i] = in->tnear;                                               \
        r->dir_x[i] = in->dir_x;                                               \
        r->dir_y[i] = in->dir_y;                                               \
        r->dir_z[i] = in->dir_z;                                               \
        r->tfar[i] = in->tfar;                                                 \
    }                                                                          \
                                                                               \
    EMBER_DEFINE_LANES4(W)                                                     \
                                                                               \
    /* The varying fields of one packet from rays[0..m] (0 < m <= W) and    \
     * its valid mask. Lanes i..i+3 go four at a time while all four exist. */ \
    EMBER_INLINE void load_ray##W(struct RTCRay##W *r, int *valid,            \
                                   const ember_rtc_ray *rays, size_t m) {      \
        size_t i = 0;                                                          \
        for (; EMBER_HAVE_SSE2 && i + EMBER_LANES4 <= m; i += EMBER_LANES4) { \
            load_lanes4_##W(r, valid, i, rays + i);                            \
        }                                                                      \
        for (; i < W; ++i) {                                                   \
            int ok = i < m && ray_is_valid(&rays[i]);                          \
            valid[i] = ok ? -1 : 0;                                            \
            load_lane##W(r, i, ok ? &rays[i] : &dummy_ray);                    \
        }                                                                      \
    }                                                                          \
                                                                               \
    /* Hit i of a packet, or the miss (Rust's `Hit::MISS`). */                 \
    EMBER_INLINE void store_lane_hit##W(ember_rtc_hit *out,                  \
                                         const struct RTCRayHit##W *rh,        \
                                         size_t i) {                           \
        if (rh->hit.geomID[i] == RTC_INVALID_GEOMETRY_ID) {                    \
            write_miss(out);                                                   \
            return;                                                            \
        }                                                                      \
        out->t = rh->ray.tfar[i];                                              \
        out->u = rh->hit.u[i];                                                 \
        out->v = rh->hit.v[i];                                                 \
        out->ng_x = rh->hit.Ng_x[i];                                           \
        out->ng_y = rh->hit.Ng_y[i];                                           \
        out->ng_z = rh->hit.Ng_z[i];                                           \
        out->geom_id = rh->hit.geomID[i];                                      \
        out->prim_id = rh->hit.primID[i];                                      \
    }                                                                          \
                                                                               \
    EMBER_CLONES static void intersect_packets##W(                             \
        RTCScene scene, query_args *q,                                         \
                                     const ember_rtc_ray *rays,                \
                                     ember_rtc_hit *hits, size_t n,            \
                                     int per_query) {                          \
        padded_rayhit##W p;                                                    \
        RTC_ALIGN(64) int valid[W];                                            \
        init_packet##W(&p.rh.ray);                                              \
        for (size_t base = 0; base < n; base += W) {                           \
            size_t m = n - base < W ? n - base : W;                            \
            load_ray##W(&p.rh.ray, valid, rays + base, m);                     \
            for (size_t i = 0; i < W; ++i) {                                   \
                p.rh.hit.geomID[i] = RTC_INVALID_GEOMETRY_ID;                  \
                p.rh.hit.instID[0][i] = RTC_INVALID_GEOMETRY_ID;               \
            }                                                                  \
            mxcsr_guard g = mxcsr_enter(per_query);                            \
            EMBER_INTERSECT(W, valid, scene, &p.rh, q);                        \
            mxcsr_leave(g);                                                    \
            size_t i = 0;                                                      \
            for (; EMBER_HAVE_SSE2 && i + EMBER_LANES4 <= m;                   \
                 i += EMBER_LANES4) {                                          \
                store_hits4_##W(&hits[base + i], &p.rh, i);                    \
            }                                                                  \
            for (; i < m; ++i) {                                               \
                store_lane_hit##W(&hits[base + i], &p.rh, i);                  \
            }                                                                  \
        }                                                                      \
    }                                                                          \
                                                                               \
    EMBER_CLONES static void occluded_packets##W(                              \
        RTCScene scene, query_args *q,                                         \
                                    const ember_rtc_ray *rays, bool *occluded, \
                                    size_t n, int per_query) {                 \
        struct RTCRay##W r;                                                    \
        RTC_ALIGN(64) int valid[W];                                            \
        init_packet##W(&r);                                                    \
        for (size_t base = 0; base < n; base += W) {                           \
            size_t m = n - base < W ? n - base : W;                            \
            load_ray##W(&r, valid, rays + base, m);                            \
            mxcsr_guard g = mxcsr_enter(per_query);                            \
            EMBER_OCCLUDED(W, valid, scene, &r, q);                            \
            mxcsr_leave(g);                                                    \
            size_t i = 0;                                                      \
            for (; EMBER_HAVE_SSE2 && i + EMBER_LANES4 <= m;                   \
                 i += EMBER_LANES4) {                                          \
                store_occluded4(&occluded[base + i], &r.tfar[i]);              \
            }                                                                  \
            for (; i < m; ++i) {                                               \
                occluded[base + i] = r.tfar[i] == -INFINITY;                   \
            }                                                                  \
        }                                                                      \
    }

#if EMBER_HAVE_SSE2
/* `ray_is_valid` of four lanes (org, tnear, dir, tfar as SoA vectors): ~0
 * in a lane whose ray is invalid. Magnitudes fit in 31 bits, so the signed
 * compares order them as unsigned ones would. */
EMBER_INLINE __m128i lanes4_invalid(__m128 ox, __m128 oy, __m128 oz,
                                     __m128 tnear, __m128 dx, __m128 dy,
                                     __m128 dz, __m128 tfar) {
    const __m128i abs_bits = _mm_set1_epi32((int)EMBER_ABS_BITS);
    const __m128i large = _mm_castps_si128(_mm_set1_ps(EMBER_MAX_COORDINATE));
    const __m128i inf = _mm_set1_epi32((int)EMBER_INF_BITS);
    const __m128i zero = _mm_setzero_si128();
    __m128i ax = _mm_and_si128(_mm_castps_si128(ox), abs_bits);
    __m128i ay = _mm_and_si128(_mm_castps_si128(oy), abs_bits);
    __m128i az = _mm_and_si128(_mm_castps_si128(oz), abs_bits);
    __m128i bx = _mm_and_si128(_mm_castps_si128(dx), abs_bits);
    __m128i by = _mm_and_si128(_mm_castps_si128(dy), abs_bits);
    __m128i bz = _mm_and_si128(_mm_castps_si128(dz), abs_bits);
    __m128i tn = _mm_castps_si128(tnear);
    __m128i tf = _mm_castps_si128(tfar);
    __m128i atn = _mm_and_si128(tn, abs_bits);
    __m128i atf = _mm_and_si128(tf, abs_bits);
    __m128i bad = _mm_or_si128(
        _mm_or_si128(_mm_cmpgt_epi32(ax, large), _mm_cmpgt_epi32(ay, large)),
        _mm_or_si128(_mm_cmpgt_epi32(az, large), _mm_cmpgt_epi32(bx, large)));
    bad = _mm_or_si128(bad, _mm_or_si128(_mm_cmpgt_epi32(by, large),
                                         _mm_cmpgt_epi32(bz, large)));
    /* tnear >= inf (inf or NaN); tfar > inf (NaN). */
    bad = _mm_or_si128(bad, _mm_cmpgt_epi32(atn, _mm_sub_epi32(inf, _mm_set1_epi32(1))));
    bad = _mm_or_si128(bad, _mm_cmpgt_epi32(atf, inf));
    /* Zero direction. */
    bad = _mm_or_si128(bad, _mm_cmpeq_epi32(_mm_or_si128(bx, _mm_or_si128(by, bz)), zero));
    /* Negative: sign bit set and not -0. */
    bad = _mm_or_si128(bad, _mm_andnot_si128(_mm_cmpeq_epi32(atn, zero), _mm_srai_epi32(tn, 31)));
    bad = _mm_or_si128(bad, _mm_andnot_si128(_mm_cmpeq_epi32(atf, zero), _mm_srai_epi32(tf, 31)));
    /* tnear > tfar (both non-negative here, so their magnitudes order them). */
    return _mm_or_si128(bad, _mm_cmpgt_epi32(atn, atf));
}

/* Four rays into lanes i..i+3 (i a multiple of 4, so the lane stores are
 * aligned), and four hits back: the transposes of the four-lane step. */
#define EMBER_DEFINE_LANES4(W)                                                 \
    EMBER_INLINE void load_lanes4_##W(struct RTCRay##W *r, int *valid,       \
                                       size_t i, const ember_rtc_ray *in) {    \
        __m128 o0 = _mm_loadu_ps(&in[0].org_x);                                \
        __m128 o1 = _mm_loadu_ps(&in[1].org_x);                                \
        __m128 o2 = _mm_loadu_ps(&in[2].org_x);                                \
        __m128 o3 = _mm_loadu_ps(&in[3].org_x);                                \
        __m128 d0 = _mm_loadu_ps(&in[0].dir_x);                                \
        __m128 d1 = _mm_loadu_ps(&in[1].dir_x);                                \
        __m128 d2 = _mm_loadu_ps(&in[2].dir_x);                                \
        __m128 d3 = _mm_loadu_ps(&in[3].dir_x);                                \
        _MM_TRANSPOSE4_PS(o0, o1, o2, o3);                                     \
        _MM_TRANSPOSE4_PS(d0, d1, d2, d3);                                     \
        _mm_store_ps(&r->org_x[i], o0);                                        \
        _mm_store_ps(&r->org_y[i], o1);                                        \
        _mm_store_ps(&r->org_z[i], o2);                                        \
        _mm_store_ps(&r->tnear[i], o3);                                        \
        _mm_store_ps(&r->dir_x[i], d0);                                        \
        _mm_store_ps(&r->dir_y[i], d1);                                        \
        _mm_store_ps(&r->dir_z[i], d2);                                        \
        _mm_store_ps(&r->tfar[i], d3);                                         \
        __m128i bad = lanes4_invalid(o0, o1, o2, o3, d0, d1, d2, d3);          \
        _mm_store_si128((__m128i *)&valid[i],                                  \
                        _mm_cmpeq_epi32(bad, _mm_setzero_si128()));            \
        int any = _mm_movemask_ps(_mm_castsi128_ps(bad));                      \
        for (size_t k = 0; any != 0 && k < EMBER_LANES4; ++k) {                \
            if (any & (1 << k)) {                                              \
                load_lane##W(r, i + k, &dummy_ray);                            \
            }                                                                  \
        }                                                                      \
    }                                                                          \
                                                                               \
    /* A miss (geomID ~0) becomes t = +inf, u = v = ng = 0, prim_id = ~0,   \
     * as `write_miss`; the other lanes keep Embree's values. */              \
    EMBER_INLINE void store_hits4_##W(ember_rtc_hit *out,                    \
                                       const struct RTCRayHit##W *rh,          \
                                       size_t i) {                             \
        __m128i geom = _mm_load_si128((const __m128i *)&rh->hit.geomID[i]);   \
        __m128 miss = _mm_castsi128_ps(                                        \
            _mm_cmpeq_epi32(geom, _mm_set1_epi32(-1)));                        \
        __m128 t = _mm_or_ps(_mm_and_ps(miss, _mm_set1_ps(INFINITY)),          \
                             _mm_andnot_ps(miss, _mm_load_ps(&rh->ray.tfar[i]))); \
        __m128 u = _mm_andnot_ps(miss, _mm_load_ps(&rh->hit.u[i]));            \
        __m128 v = _mm_andnot_ps(miss, _mm_load_ps(&rh->hit.v[i]));            \
        __m128 nx = _mm_andnot_ps(miss, _mm_load_ps(&rh->hit.Ng_x[i]));        \
        __m128 ny = _mm_andnot_ps(miss, _mm_load_ps(&rh->hit.Ng_y[i]));        \
        __m128 nz = _mm_andnot_ps(miss, _mm_load_ps(&rh->hit.Ng_z[i]));        \
        __m128 g = _mm_castsi128_ps(geom);                                     \
        __m128 prim = _mm_or_ps(                                               \
            miss, _mm_load_ps((const float *)&rh->hit.primID[i]));             \
        _MM_TRANSPOSE4_PS(t, u, v, nx);                                        \
        _MM_TRANSPOSE4_PS(ny, nz, g, prim);                                    \
        _mm_storeu_ps(&out[0].t, t);                                           \
        _mm_storeu_ps(&out[0].ng_y, ny);                                       \
        _mm_storeu_ps(&out[1].t, u);                                           \
        _mm_storeu_ps(&out[1].ng_y, nz);                                       \
        _mm_storeu_ps(&out[2].t, v);                                           \
        _mm_storeu_ps(&out[2].ng_y, g);                                        \
        _mm_storeu_ps(&out[3].t, nx);                                          \
        _mm_storeu_ps(&out[3].ng_y, prim);                                     \
    }
#else
#define EMBER_DEFINE_LANES4(W)                                                 \
    EMBER_INLINE void load_lanes4_##W(struct RTCRay##W *r, int *valid,       \
                                       size_t i, const ember_rtc_ray *in) {    \
        (void)r, (void)valid, (void)i, (void)in;                               \
    }                                                                          \
    EMBER_INLINE void store_hits4_##W(ember_rtc_hit *out,                    \
                                       const struct RTCRayHit##W *rh,          \
                                       size_t i) {                             \
        (void)out, (void)rh, (void)i;                                          \
    }
#endif

EMBER_DEFINE_PACKETS(4)
EMBER_DEFINE_PACKETS(8)
EMBER_DEFINE_PACKETS(16)

/* ------------------------------------------------- batch entry points */

static ember_rtc_status intersect_many(const ember_rtc_scene *s,
                                       const ember_rtc_ray *rays,
                                       ember_rtc_hit *hits, size_t n,
                                       uint32_t mode, uint32_t flags,
                                       uint32_t mxcsr_policy) {
    if (s == NULL || (n > 0 && (rays == NULL || hits == NULL))) {
        return status_of(EMBER_RTC_ERROR_NULL_HANDLE, "ember_rtc_intersect");
    }
    query_args q;
    query_args_init(&q, flags);
    int per_query = mxcsr_policy == EMBER_RTC_MXCSR_PER_QUERY;
    (void)rtcGetDeviceError(s->device);
    mxcsr_guard g = mxcsr_enter(mxcsr_policy == EMBER_RTC_MXCSR_ONCE);
    const char *call = "rtcIntersect1";
    int supported = 1;
    switch (mode) {
    case EMBER_RTC_MODE_LOOP:
        intersect_loop(s->rtc, &q, rays, hits, n, per_query);
        break;
    case EMBER_RTC_MODE_STREAM:
        call = "rtcIntersect1M";
#if RTC_VERSION_MAJOR < 4
        intersect_stream(s->rtc, &q, rays, hits, n, per_query);
#else
        supported = 0;
#endif
        break;
    case EMBER_RTC_MODE_PACKET4:
        call = "rtcIntersect4";
        intersect_packets4(s->rtc, &q, rays, hits, n, per_query);
        break;
    case EMBER_RTC_MODE_PACKET8:
        call = "rtcIntersect8";
        intersect_packets8(s->rtc, &q, rays, hits, n, per_query);
        break;
    case EMBER_RTC_MODE_PACKET16:
        call = "rtcIntersect16";
        intersect_packets16(s->rtc, &q, rays, hits, n, per_query);
        break;
    default:
        supported = 0;
        break;
    }
    mxcsr_leave(g);
    if (!supported) {
        return status_of(EMBER_RTC_ERROR_UNSUPPORTED_MODE, call);
    }
    return device_status(s->device, call);
}

static ember_rtc_status occluded_many(const ember_rtc_scene *s,
                                      const ember_rtc_ray *rays,
                                      bool *occluded, size_t n, uint32_t mode,
                                      uint32_t flags, uint32_t mxcsr_policy) {
    if (s == NULL || (n > 0 && (rays == NULL || occluded == NULL))) {
        return status_of(EMBER_RTC_ERROR_NULL_HANDLE, "ember_rtc_occluded");
    }
    query_args q;
    query_args_init(&q, flags);
    int per_query = mxcsr_policy == EMBER_RTC_MXCSR_PER_QUERY;
    (void)rtcGetDeviceError(s->device);
    mxcsr_guard g = mxcsr_enter(mxcsr_policy == EMBER_RTC_MXCSR_ONCE);
    const char *call = "rtcOccluded1";
    int supported = 1;
    switch (mode) {
    case EMBER_RTC_MODE_LOOP:
        occluded_loop(s->rtc, &q, rays, occluded, n, per_query);
        break;
    case EMBER_RTC_MODE_STREAM:
        call = "rtcOccluded1M";
#if RTC_VERSION_MAJOR < 4
        occluded_stream(s->rtc, &q, rays, occluded, n, per_query);
#else
        supported = 0;
#endif
        break;
    case EMBER_RTC_MODE_PACKET4:
        call = "rtcOccluded4";
        occluded_packets4(s->rtc, &q, rays, occluded, n, per_query);
        break;
    case EMBER_RTC_MODE_PACKET8:
        call = "rtcOccluded8";
        occluded_packets8(s->rtc, &q, rays, occluded, n, per_query);
        break;
    case EMBER_RTC_MODE_PACKET16:
        call = "rtcOccluded16";
        occluded_packets16(s->rtc, &q, rays, occluded, n, per_query);
        break;
    default:
        supported = 0;
        break;
    }
    mxcsr_leave(g);
    if (!supported) {
        return status_of(EMBER_RTC_ERROR_UNSUPPORTED_MODE, call);
    }
    return device_status(s->device, call);
}

ember_rtc_status ember_rtc_intersect_batch(const ember_rtc_scene *s,
                                           const ember_rtc_ray *rays,
                                           ember_rtc_hit *hits, size_t n,
                                           uint32_t mode, uint32_t flags) {
    return intersect_many(s, rays, hits, n, mode, flags, EMBER_RTC_MXCSR_ONCE);
}

ember_rtc_status ember_rtc_occluded_batch(const ember_rtc_scene *s,
                                          const ember_rtc_ray *rays,
                                          bool *occluded, size_t n,
                                          uint32_t mode, uint32_t flags) {
    return occluded_many(s, rays, occluded, n, mode, flags,
                         EMBER_RTC_MXCSR_ONCE);
}

ember_rtc_status ember_rtc_native_intersect(const ember_rtc_scene *s,
                                            const ember_rtc_ray *rays,
                                            ember_rtc_hit *hits, size_t n,
                                            uint32_t mode, uint32_t flags,
                                            uint32_t mxcsr_policy) {
    return intersect_many(s, rays, hits, n, mode, flags, mxcsr_policy);
}

ember_rtc_status ember_rtc_native_occluded(const ember_rtc_scene *s,
                                           const ember_rtc_ray *rays,
                                           bool *occluded, size_t n,
                                           uint32_t mode, uint32_t flags,
                                           uint32_t mxcsr_policy) {
    return occluded_many(s, rays, occluded, n, mode, flags, mxcsr_policy);
}
