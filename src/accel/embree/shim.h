/*
 * ember's C ABI over Intel Embree 3 and 4 ("the shim").
 *
 * One small, version-independent surface: opaque device and scene handles,
 * POD rays and hits whose layout equals ember's Rust `Ray` and `Hit`
 * (`#[repr(C)]`, 32 bytes each), and status codes instead of callbacks.
 *
 * Rules every function follows:
 *  - Errors: every fallible call returns an `ember_rtc_status` whose code is
 *    what `rtcGetDeviceError` reported on the calling thread (Embree keeps one
 *    error code per thread and device), plus the name of the Embree call that
 *    failed. Nothing prints, nothing aborts, no error callback is installed.
 *  - FTZ/DAZ: every tracing function saves MXCSR, sets flush-to-zero and
 *    denormals-are-zero, traces, and restores MXCSR before it returns, so the
 *    caller's floating-point environment is never changed.
 *  - Rays: the caller passes only valid rays (finite origin and direction,
 *    non-zero direction, 0 <= tnear <= tfar, tfar not NaN; Rust's
 *    `Ray::is_valid`). Debian's Embree is built without invalid-ray
 *    protection. Exception: the batch and native calls in the packet modes
 *    take any rays; they check each one as they convert it into a packet
 *    lane, mask invalid ones off (never handing them to Embree) and report
 *    them as misses and not occluded.
 *  - Masks: every geometry gets mask 0xFFFFFFFF and every ray mask 0xFFFFFFFF,
 *    so Embree 3 (geometry mask default ~0) and Embree 4 (default 1) agree.
 *  - Hits are Embree's raw answer: `prim_id` is the index in the buffer that
 *    was attached; the caller maps it back to its input numbering.
 */
#ifndef EMBER_RTC_SHIM_H
#define EMBER_RTC_SHIM_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Opaque handles. */
typedef struct ember_rtc_device ember_rtc_device;
typedef struct ember_rtc_scene ember_rtc_scene;

/* A ray segment o + t d, t in [tnear, tfar]. Same layout as Rust `Ray`. */
typedef struct ember_rtc_ray {
    float org_x, org_y, org_z, tnear;
    float dir_x, dir_y, dir_z, tfar;
} ember_rtc_ray;

/* A closest hit. Same layout as Rust `Hit`. A miss has geom_id = ~0u,
 * t = +inf and every other field 0 (Rust's `Hit::MISS`). */
typedef struct ember_rtc_hit {
    float t, u, v;
    float ng_x, ng_y, ng_z;
    uint32_t geom_id, prim_id;
} ember_rtc_hit;

/* code 0 = success; 1..7 are RTCError values; >= 100 are the shim's own. */
typedef struct ember_rtc_status {
    int32_t code;
    /* Static string naming the call that failed (NULL on success). */
    const char *call;
} ember_rtc_status;

#define EMBER_RTC_ERROR_UNSUPPORTED_MODE 100 /* batch mode not in this Embree */
#define EMBER_RTC_ERROR_NULL_HANDLE 101      /* a NULL handle was passed */
#define EMBER_RTC_ERROR_OUT_OF_HOST_MEMORY 102 /* malloc failed in the shim */

/* Build quality (RTC_BUILD_QUALITY_*). */
#define EMBER_RTC_QUALITY_LOW 0
#define EMBER_RTC_QUALITY_MEDIUM 1
#define EMBER_RTC_QUALITY_HIGH 2

/* Scene flags. */
#define EMBER_RTC_SCENE_ROBUST 1u

/* Batch modes. */
#define EMBER_RTC_MODE_LOOP 0     /* rtcIntersect1/rtcOccluded1 in a C loop */
#define EMBER_RTC_MODE_STREAM 1   /* rtcIntersect1M/rtcOccluded1M (Embree 3) */
#define EMBER_RTC_MODE_PACKET4 4  /* rtcIntersect4/rtcOccluded4 */
#define EMBER_RTC_MODE_PACKET8 8  /* rtcIntersect8/rtcOccluded8 */
#define EMBER_RTC_MODE_PACKET16 16 /* rtcIntersect16/rtcOccluded16 */

/* Query flags. */
#define EMBER_RTC_COHERENT 1u /* RTC_INTERSECT_CONTEXT_FLAG_COHERENT (3),
                                 RTC_RAY_QUERY_FLAG_COHERENT (4) */

/* MXCSR handling of the native loops (the public batch calls always use
 * EMBER_RTC_MXCSR_ONCE). */
#define EMBER_RTC_MXCSR_UNTOUCHED 0 /* leave MXCSR alone (measurement only) */
#define EMBER_RTC_MXCSR_ONCE 1      /* save/set/restore once per call */
#define EMBER_RTC_MXCSR_PER_QUERY 2 /* ... around every Embree query */

typedef struct ember_rtc_device_info {
    uint32_t header_version;  /* RTC_VERSION of the header compiled against */
    uint32_t library_version; /* RTC_DEVICE_PROPERTY_VERSION of the library */
    uint8_t ray_mask_supported;
    uint8_t native_ray4;
    uint8_t native_ray8;
    uint8_t native_ray16;
    uint8_t ray_stream;          /* Embree 3 only */
    uint8_t ignore_invalid_rays; /* invalid-ray protection compiled in */
    uint8_t backface_culling;
    uint8_t tasking_system; /* 0 internal, 1 TBB, 2 PPL */
} ember_rtc_device_info;

/* ---------------------------------------------------------------- device */

/* Creates a device with Embree's configuration string (e.g. "threads=2").
 * On success *out owns the device; release it with ember_rtc_device_release
 * after every scene created on it is released. */
ember_rtc_status ember_rtc_device_new(const char *config,
                                      ember_rtc_device **out);
void ember_rtc_device_release(ember_rtc_device *device);
void ember_rtc_device_get_info(const ember_rtc_device *device,
                               ember_rtc_device_info *out);
/* Bytes Embree currently holds on this device, and the most it held since
 * creation, as its memory monitor reported them. */
int64_t ember_rtc_device_memory_bytes(const ember_rtc_device *device);
int64_t ember_rtc_device_memory_peak(const ember_rtc_device *device);

/* ----------------------------------------------------------------- scene */

ember_rtc_status ember_rtc_scene_new(ember_rtc_device *device,
                                     uint32_t quality, uint32_t flags,
                                     ember_rtc_scene **out);
/* Attaches a triangle mesh as geometry `geom_id`, sharing (not copying) the
 * buffers: `vertices` has `vertex_count` elements of 16 bytes (x, y, z,
 * padding), `indices` has `triangle_count` triples of uint32 followed by at
 * least 4 readable bytes (Embree may load the last element with a 16-byte
 * load). Both must stay alive and unchanged while the scene exists. */
ember_rtc_status ember_rtc_scene_attach_triangles(
    ember_rtc_scene *scene, uint32_t geom_id, const float *vertices,
    size_t vertex_count, const uint32_t *indices, size_t triangle_count);
/* Attaches `count` spheres (x, y, z, radius as 4 floats each, shared) as
 * geometry `geom_id` (RTC_GEOMETRY_TYPE_SPHERE_POINT). */
ember_rtc_status ember_rtc_scene_attach_spheres(ember_rtc_scene *scene,
                                                uint32_t geom_id,
                                                const float *spheres,
                                                size_t count);
/* Builds the acceleration structure. No attach after this. */
ember_rtc_status ember_rtc_scene_commit(ember_rtc_scene *scene);
void ember_rtc_scene_release(ember_rtc_scene *scene);

/* ----------------------------------------------------------------- trace */

/* Single-ray queries on a committed scene. They do not read the device error
 * (rtcGetDeviceError would cost ~5% of a ray); Embree's release build raises
 * no error from these calls for a committed scene and a valid ray. */
void ember_rtc_intersect1(const ember_rtc_scene *scene,
                          const ember_rtc_ray *ray, ember_rtc_hit *hit);
bool ember_rtc_occluded1(const ember_rtc_scene *scene,
                         const ember_rtc_ray *ray);
/* As ember_rtc_intersect1 with an explicit ray mask (tests of the mask trap). */
void ember_rtc_intersect1_masked(const ember_rtc_scene *scene,
                                 const ember_rtc_ray *ray, uint32_t mask,
                                 ember_rtc_hit *hit);

/* Batch queries: n rays with `mode` (EMBER_RTC_MODE_*) and `flags`
 * (EMBER_RTC_COHERENT or 0); MXCSR is set once per call. */
ember_rtc_status ember_rtc_intersect_batch(const ember_rtc_scene *scene,
                                           const ember_rtc_ray *rays,
                                           ember_rtc_hit *hits, size_t n,
                                           uint32_t mode, uint32_t flags);
ember_rtc_status ember_rtc_occluded_batch(const ember_rtc_scene *scene,
                                          const ember_rtc_ray *rays,
                                          bool *occluded, size_t n,
                                          uint32_t mode, uint32_t flags);

/* The same work as the batch calls with a chosen MXCSR policy: the "native
 * loop" that measures what the Rust API costs on top of plain C. */
ember_rtc_status ember_rtc_native_intersect(const ember_rtc_scene *scene,
                                            const ember_rtc_ray *rays,
                                            ember_rtc_hit *hits, size_t n,
                                            uint32_t mode, uint32_t flags,
                                            uint32_t mxcsr_policy);
ember_rtc_status ember_rtc_native_occluded(const ember_rtc_scene *scene,
                                           const ember_rtc_ray *rays,
                                           bool *occluded, size_t n,
                                           uint32_t mode, uint32_t flags,
                                           uint32_t mxcsr_policy);

/* ------------------------------------------------------------- utilities */

/* RTC_VERSION of the header the shim was compiled against. */
uint32_t ember_rtc_header_version(void);
/* The calling thread's MXCSR (0 on targets without one). */
uint32_t ember_rtc_read_mxcsr(void);
/* Traces one ray like ember_rtc_intersect1 and reports the MXCSR value seen
 * while tracing (tests check FTZ|DAZ were set, and restored afterwards). */
uint32_t ember_rtc_mxcsr_while_tracing(const ember_rtc_scene *scene,
                                       const ember_rtc_ray *ray);
/* A static, human-readable name for a status code. */
const char *ember_rtc_error_name(int32_t code);

#ifdef __cplusplus
}
#endif

#endif /* EMBER_RTC_SHIM_H */
