/* Seed corpus generator for tools/fuzz/fuzz_map_file.c.
 *
 *     make_map_corpus OUTDIR
 *
 * writes OUTDIR/seed-*.axm: small maps of both kinds built from the test
 * fixtures (tests/support/fixtures.c) with axc_map_build and encoded with
 * axc_map_encode: every view kind, maps with and without invalid entries,
 * meshes at grid_log2 1, 3 and 8 (a single cell) and a one-pixel view.
 * Each file is decoded again before it is written. `make fuzz-map-seeds`
 * (fuzz.mk) refreshes tools/fuzz/corpus-map/ with it; keep the total well
 * under 100 KB.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "axcam_map.h"
#include "support/fixtures.h"

#define MAX_W 48
#define MAX_H 32

static uint32_t map_buf[(6 * MAX_W * MAX_H + 3) / 4];
static uint32_t file_buf[(6 * MAX_W * MAX_H + 64 + 3) / 4];
static const char *outdir;
static int failures;

static void seed(const char *name, int fixture, int32_t view_kind, uint32_t w, uint32_t h,
                 float fov, int32_t depth_kind, int32_t map_kind, uint32_t g)
{
    axc_params p;
    axc_model m;
    axc_view v;
    axc_map map, back;
    size_t n = 0;
    fixture_params(fixture, &p);
    int err = axc_model_init(&m, &p);
    if (!err) err = axc_view_init(&v, view_kind, w, h, fov);
    v.depth_kind = depth_kind;
    v.depth = 0.5f;
    if (!err) err = axc_map_build(&map, &m, &v, map_kind, g, map_buf, sizeof map_buf, 0, h);
    if (!err) err = axc_map_encode(&map, file_buf, sizeof file_buf, &n);
    if (!err) err = axc_map_decode(&back, file_buf, n);
    if (err) {
        fprintf(stderr, "make_map_corpus: %s: %s\n", name, axc_strerror(err));
        ++failures;
        return;
    }
    char path[1024];
    snprintf(path, sizeof path, "%s/seed-%s.axm", outdir, name);
    FILE *fp = fopen(path, "wb");
    if (!fp || fwrite(file_buf, 1, n, fp) != n || fclose(fp) != 0) {
        fprintf(stderr, "make_map_corpus: cannot write %s\n", path);
        ++failures;
        return;
    }
    printf("%s: %zu bytes\n", path, n);
}

int main(int argc, char **argv)
{
    if (argc != 2) {
        fprintf(stderr, "usage: make_map_corpus OUTDIR\n");
        return 2;
    }
    outdir = argv[1];
    seed("full-perspective", FIXTURE_CENTRAL6, AXC_VIEW_PERSPECTIVE, 16, 12, 120.0f,
         AXC_DEPTH_INFINITY, AXC_MAP_FULL, 0);
    seed("full-equirect-invalid", FIXTURE_NONCENTRAL185, AXC_VIEW_EQUIRECT, 24, 12, 360.0f,
         AXC_DEPTH_PLANE, AXC_MAP_FULL, 0);
    seed("full-fisheye", FIXTURE_TABLE, AXC_VIEW_FISHEYE, 12, 10, 200.0f, AXC_DEPTH_SPHERE,
         AXC_MAP_FULL, 0);
    seed("full-one-pixel", FIXTURE_OCAMCALIB, AXC_VIEW_CYLINDRICAL, 1, 1, 90.0f,
         AXC_DEPTH_INFINITY, AXC_MAP_FULL, 0);
    seed("mesh-g1-perspective", FIXTURE_NONCENTRAL185, AXC_VIEW_PERSPECTIVE, 20, 15, 100.0f,
         AXC_DEPTH_INFINITY, AXC_MAP_MESH, 1);
    seed("mesh-g3-equirect-invalid", FIXTURE_CENTRAL6, AXC_VIEW_EQUIRECT, 48, 32, 360.0f,
         AXC_DEPTH_INFINITY, AXC_MAP_MESH, 3);
    seed("mesh-g8-one-cell", FIXTURE_OCAMCALIB, AXC_VIEW_PERSPECTIVE, 40, 30, 90.0f,
         AXC_DEPTH_INFINITY, AXC_MAP_MESH, 8);
    seed("mesh-g2-cylindrical", FIXTURE_TABLE, AXC_VIEW_CYLINDRICAL, 33, 17, 200.0f,
         AXC_DEPTH_SPHERE, AXC_MAP_MESH, 2);
    return failures ? 1 : 0;
}
