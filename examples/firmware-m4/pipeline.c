/* pipeline.c — see pipeline.h. No heap: every buffer is static. */
#include "pipeline.h"

#include "axcam.h"
#include "axcam_map.h"

static axc_model camera;
/* uint32_t: the 4-byte alignment axc_map_build needs */
static uint32_t mesh_buffer[AXC_MAP_SIZE(AXC_MAP_MESH, VIEW_WIDTH, VIEW_HEIGHT, MESH_GRID_LOG2) / 4u];
static uint8_t frame[MAX_FRAME_BYTES];
static uint8_t view_frame[VIEW_WIDTH * VIEW_HEIGHT];

/* A camera frame that is the same on every machine: a checkerboard of 24 px
   squares with a diagonal ramp, so that a wrong map or kernel shows. */
static void make_frame(uint32_t width, uint32_t height)
{
    uint32_t x, y;
    for (y = 0; y < height; ++y)
        for (x = 0; x < width; ++x) {
            const uint32_t check = ((x / 24u) + (y / 24u)) & 1u;
            frame[y * width + x] = (uint8_t)(check ? 200u - (x + y) % 64u : 30u + (x * 3u + y) % 40u);
        }
}

static int fail(pipeline_result *r, const char *step, int error)
{
    r->error = error;
    r->step = step;
    return error;
}

void pipeline_run(const void *params, size_t size, pipeline_result *r)
{
    axc_view view;
    axc_map map;
    axc_image src, dst;
    const uint8_t border[3] = {0, 0, 0};
    uint32_t row;
    int err;

    r->error = 0;
    r->step = "";
    r->mesh_crc = r->view_crc = 0;
    r->mesh_bytes = (uint32_t)axc_map_size(AXC_MAP_MESH, VIEW_WIDTH, VIEW_HEIGHT, MESH_GRID_LOG2);
    r->static_bytes = (uint32_t)(sizeof camera + sizeof mesh_buffer + sizeof frame + sizeof view_frame);

    if ((err = axc_model_load(&camera, params, size)) != 0) { fail(r, "axc_model_load", err); return; }
    if ((size_t)camera.image_width * camera.image_height > sizeof frame) {
        fail(r, "frame buffer", AXC_E_BUFFER_TOO_SMALL);
        return;
    }
    if ((err = axc_view_init(&view, AXC_VIEW_PERSPECTIVE, VIEW_WIDTH, VIEW_HEIGHT, VIEW_FOV_DEG)) != 0) {
        fail(r, "axc_view_init", err);
        return;
    }
    err = axc_map_build(&map, &camera, &view, AXC_MAP_MESH, MESH_GRID_LOG2, mesh_buffer, sizeof mesh_buffer,
                        0, VIEW_HEIGHT);
    if (err) { fail(r, "axc_map_build", err); return; }
    r->mesh_crc = axc_crc32(0, map.xy, (size_t)map.cols * map.rows * 2u * sizeof(int16_t));

    make_frame(camera.image_width, camera.image_height);
    if ((err = axc_image_init(&src, AXC_PIXEL_GREY, camera.image_width, camera.image_height, frame)) != 0 ||
        (err = axc_image_init(&dst, AXC_PIXEL_GREY, VIEW_WIDTH, VIEW_HEIGHT, view_frame)) != 0) {
        fail(r, "axc_image_init", err);
        return;
    }
    /* band by band, as a device would between DMA transfers */
    for (row = 0; row < VIEW_HEIGHT; row += BAND_ROWS) {
        const uint32_t end = row + BAND_ROWS < VIEW_HEIGHT ? row + BAND_ROWS : VIEW_HEIGHT;
        if ((err = axc_remap(&map, &src, &dst, AXC_BORDER_CONSTANT, border, row, end)) != 0) {
            fail(r, "axc_remap", err);
            return;
        }
    }
    r->view_crc = axc_crc32(0, view_frame, sizeof view_frame);
}
