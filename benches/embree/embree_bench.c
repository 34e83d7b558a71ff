/* Reference tool (never built by cargo or CI): traces a `raytracer bench` ray file
 * with Intel Embree 3's C API, one rtcIntersect1/rtcOccluded1 per ray, and prints
 * the same figures as `raytracer bench rays` (one JSON line per ray file and query,
 * like its --json): load and build time, Mrays/s (median of 5 timed
 * passes after a warm-up), hits and the sum of hit distances.
 *
 *   apt-get install libembree-dev
 *   cc -O2 -o embree_bench benches/embree/embree_bench.c -lembree3 -lpthread -lm
 *   ./embree_bench MESH.obj RAYS.bin... [--occluded|--both] [--threads N] [--build-threads N] [--robust]
 *
 * `--robust` builds the scene with RTC_SCENE_FLAG_ROBUST, Embree's watertight mode: its
 * default triangle test lets rays through shared edges of long thin triangles (the
 * slivers' camera rays find 0.034 % fewer hits than ours), so hit counts are compared
 * with this mode and speed with the default (benches/scale.py does both).
 *
 * `bvh_bytes` is what Embree allocated during rtcCommitScene and still holds after it
 * (its BVH and its triangle blocks; the vertex and index buffers are counted apart),
 * from its memory-monitor callback; `build_peak_bytes` the most it held during the build.
 *
 * Vertices are read as double then rounded to float, as the renderer's loader does,
 * so both tracers see the same f32 triangles. Faces: `f a b c ...` (v, v/vt, v//vn,
 * v/vt/vn; negative indices), fanned into triangles. */
#include <embree3/rtcore.h>
#include <math.h>
#include <stdbool.h>
#include <sys/types.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef struct { float *v; size_t nv, cv; unsigned *f; size_t nf, cf; } Mesh;
typedef struct { float o[3], d[3]; } FileRay;

static void die(const char *what, const char *path) {
    fprintf(stderr, "error: %s: %s\n", path, what);
    exit(2);
}

static void push_vertex(Mesh *m, float x, float y, float z) {
    if (m->nv == m->cv) { m->cv = m->cv ? 2 * m->cv : 1024; m->v = realloc(m->v, m->cv * 3 * sizeof(float)); }
    m->v[3 * m->nv] = x; m->v[3 * m->nv + 1] = y; m->v[3 * m->nv + 2] = z; m->nv++;
}

static void push_face(Mesh *m, unsigned a, unsigned b, unsigned c) {
    if (m->nf == m->cf) { m->cf = m->cf ? 2 * m->cf : 1024; m->f = realloc(m->f, m->cf * 3 * sizeof(unsigned)); }
    m->f[3 * m->nf] = a; m->f[3 * m->nf + 1] = b; m->f[3 * m->nf + 2] = c; m->nf++;
}

static Mesh load_obj(const char *path) {
    Mesh m = {0};
    FILE *file = fopen(path, "r");
    if (!file) die("cannot open", path);
    char line[4096];
    while (fgets(line, sizeof line, file)) {
        char *p = line;
        while (*p == ' ' || *p == '\t') p++;
        if (p[0] == 'v' && (p[1] == ' ' || p[1] == '\t')) {
            char *end = p + 1;
            double x = strtod(end, &end), y = strtod(end, &end), z = strtod(end, &end);
            push_vertex(&m, (float)x, (float)y, (float)z);
        } else if (p[0] == 'f' && (p[1] == ' ' || p[1] == '\t')) {
            long idx[64]; int n = 0; char *q = p + 1;
            while (n < 64) {
                while (*q == ' ' || *q == '\t') q++;
                if (*q == '\0' || *q == '\n' || *q == '\r') break;
                long i = strtol(q, &q, 10);
                idx[n++] = i < 0 ? (long)m.nv + i : i - 1;
                while (*q && *q != ' ' && *q != '\t' && *q != '\n') q++;
            }
            for (int k = 1; k + 1 < n; k++) push_face(&m, (unsigned)idx[0], (unsigned)idx[k], (unsigned)idx[k + 1]);
        }
    }
    fclose(file);
    return m;
}

static FileRay *load_rays(const char *path, size_t *count) {
    FILE *file = fopen(path, "rb");
    if (!file) die("cannot open", path);
    fseek(file, 0, SEEK_END); long bytes = ftell(file); fseek(file, 0, SEEK_SET);
    if (bytes <= 0 || bytes % 24) die("not a whole number of 24-byte rays", path);
    FileRay *rays = malloc((size_t)bytes);
    if (fread(rays, 1, (size_t)bytes, file) != (size_t)bytes) die("short read", path);
    fclose(file);
    *count = (size_t)bytes / 24;
    return rays;
}

typedef struct { RTCScene scene; const FileRay *rays; size_t first, count; int occluded; long hits; double sum_t; } Work;

static void *trace(void *arg) {
    Work *w = arg;
    struct RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    w->hits = 0; w->sum_t = 0.0;
    for (size_t i = w->first; i < w->first + w->count; i++) {
        const FileRay *r = &w->rays[i];
        if (w->occluded) {
            struct RTCRay ray = {r->o[0], r->o[1], r->o[2], 0.0f, r->d[0], r->d[1], r->d[2], 0.0f, INFINITY, -1u, 0, 0};
            rtcOccluded1(w->scene, &context, &ray);
            w->hits += ray.tfar < 0.0f; /* Embree marks an occluded ray with tfar = -inf */
        } else {
            struct RTCRayHit rh;
            memset(&rh, 0, sizeof rh);
            rh.ray.org_x = r->o[0]; rh.ray.org_y = r->o[1]; rh.ray.org_z = r->o[2];
            rh.ray.dir_x = r->d[0]; rh.ray.dir_y = r->d[1]; rh.ray.dir_z = r->d[2];
            rh.ray.tnear = 0.0f; rh.ray.tfar = INFINITY; rh.ray.mask = -1u;
            rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
            rtcIntersect1(w->scene, &context, &rh);
            if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID) { w->hits++; w->sum_t += rh.ray.tfar; }
        }
    }
    return NULL;
}

static double now(void) {
    struct timespec t; clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* CPU seconds of the process, all threads (what `raytracer bench` reports beside the
 * wall clock: on a shared machine it measures the neighbours much less). */
static double cpu(void) {
    struct timespec t; clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}

/* One pass over every ray on `threads` threads; per-thread sums are added in order. */
static double pass(RTCScene scene, const FileRay *rays, size_t n, int occluded, int threads, long *hits, double *sum_t,
                   double *cpu_seconds) {
    pthread_t tid[256]; Work work[256];
    double start = now(), cpu_start = cpu();
    for (int t = 0; t < threads; t++) {
        size_t first = n * t / threads, last = n * (t + 1) / threads;
        work[t] = (Work){scene, rays, first, last - first, occluded, 0, 0.0};
        pthread_create(&tid[t], NULL, trace, &work[t]);
    }
    *hits = 0; *sum_t = 0.0;
    for (int t = 0; t < threads; t++) { pthread_join(tid[t], NULL); *hits += work[t].hits; *sum_t += work[t].sum_t; }
    *cpu_seconds = cpu() - cpu_start;
    return now() - start;
}

/* Bytes Embree holds, counted by its memory monitor (atomic: its builder is threaded). */
static long long held, peak;
static bool monitor(void *user, ssize_t bytes, bool post) {
    (void)user; (void)post;
    long long now_held = __atomic_add_fetch(&held, (long long)bytes, __ATOMIC_RELAXED);
    long long old = __atomic_load_n(&peak, __ATOMIC_RELAXED);
    while (now_held > old && !__atomic_compare_exchange_n(&peak, &old, now_held, 0, __ATOMIC_RELAXED, __ATOMIC_RELAXED)) {}
    return true;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Traces one ray file with one query and prints its JSON line. */
static void run(RTCScene scene, const char *mesh, size_t triangles, const char *path, int occluded, int threads,
                int build_threads, int robust, double load, double build, double build_cpu, long long bvh_bytes,
                long long build_peak) {
    size_t n; FileRay *rays = load_rays(path, &n);
    long hits; double sum_t, seconds[5], cpu_seconds[5];
    pass(scene, rays, n, occluded, threads, &hits, &sum_t, &cpu_seconds[0]); /* warm-up */
    for (int i = 0; i < 5; i++) seconds[i] = pass(scene, rays, n, occluded, threads, &hits, &sum_t, &cpu_seconds[i]);
    double sorted[5]; memcpy(sorted, seconds, sizeof sorted); qsort(sorted, 5, sizeof(double), by_value);
    qsort(cpu_seconds, 5, sizeof(double), by_value);
    printf("{\"tracer\":\"embree-%d.%d.%d\",\"robust\":%s,\"mesh\":\"%s\",\"rays_file\":\"%s\",\"query\":\"%s\",\"triangles\":%zu,"
           "\"rays\":%zu,\"threads\":%d,\"build_threads\":%d,\"load_seconds\":%.6f,\"build_seconds\":%.6f,"
           "\"build_cpu_seconds\":%.6f,"
           "\"bvh_bytes\":%lld,\"build_peak_bytes\":%lld,\"pass_seconds\":[%.6f,%.6f,%.6f,%.6f,%.6f],"
           "\"median_seconds\":%.6f,\"median_cpu_seconds\":%.6f,\"mrays_per_second\":%.3f,\"hits\":%ld,\"sum_t\":%.6f}\n",
           RTC_VERSION_MAJOR, RTC_VERSION_MINOR, RTC_VERSION_PATCH, robust ? "true" : "false", mesh, path, occluded ? "occluded" : "closest",
           triangles, n, threads, build_threads, load, build, build_cpu, bvh_bytes, build_peak, seconds[0], seconds[1],
           seconds[2], seconds[3], seconds[4], sorted[2], cpu_seconds[2], n / sorted[2] / 1e6, hits, occluded ? 0.0 : sum_t);
    fflush(stdout);
    free(rays);
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s MESH.obj RAYS.bin... [--occluded|--both] [--threads N] [--build-threads N] [--robust]\n",
                argv[0]);
        return 2;
    }
    int occluded = 0, both = 0, robust = 0, threads = 2, build_threads = 1, files = 0;
    const char *ray_files[64];
    for (int i = 2; i < argc; i++) {
        if (!strcmp(argv[i], "--occluded")) occluded = 1;
        else if (!strcmp(argv[i], "--both")) both = 1;
        else if (!strcmp(argv[i], "--robust")) robust = 1;
        else if (!strcmp(argv[i], "--threads") && i + 1 < argc) threads = atoi(argv[++i]);
        else if (!strcmp(argv[i], "--build-threads") && i + 1 < argc) build_threads = atoi(argv[++i]);
        else if (files < 64) ray_files[files++] = argv[i];
    }
    if (threads < 1 || threads > 256) die("--threads must be 1 to 256", argv[0]);
    if (build_threads < 1 || build_threads > 256) die("--build-threads must be 1 to 256", argv[0]);
    double start = now();
    Mesh mesh = load_obj(argv[1]);
    double load = now() - start;
    /* Embree builds on `build_threads` TBB threads (1 by default) and we trace on our
     * own threads: with more, its idle TBB workers spin beside ours on this 2-core
     * machine and slow the tracing, so compare tracing with the default. */
    char config[64];
    snprintf(config, sizeof config, "threads=%d", build_threads);
    RTCDevice device = rtcNewDevice(config);
    rtcSetDeviceMemoryMonitorFunction(device, monitor, NULL);
    start = now();
    RTCScene scene = rtcNewScene(device);
    if (robust) rtcSetSceneFlags(scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geometry = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *v = rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), mesh.nv);
    memcpy(v, mesh.v, mesh.nv * 3 * sizeof(float));
    unsigned *f = rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), mesh.nf);
    memcpy(f, mesh.f, mesh.nf * 3 * sizeof(unsigned));
    rtcCommitGeometry(geometry);
    rtcAttachGeometry(scene, geometry);
    rtcReleaseGeometry(geometry);
    long long before = held;
    peak = held;
    double cpu_start = cpu();
    rtcCommitScene(scene);
    double build = now() - start, build_cpu = cpu() - cpu_start;
    long long bvh_bytes = held - before, build_peak = peak - before;
    for (int i = 0; i < files; i++) {
        for (int q = both ? 0 : occluded; q <= (both ? 1 : occluded); q++)
            run(scene, argv[1], mesh.nf, ray_files[i], q, threads, build_threads, robust, load, build, build_cpu,
                bvh_bytes, build_peak);
    }
    rtcReleaseScene(scene);
    rtcReleaseDevice(device);
    return 0;
}
