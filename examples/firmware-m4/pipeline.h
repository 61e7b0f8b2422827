/* pipeline.h — the firmware example's work, the same on the device and on
   the host: load the camera from its parameter file, build a mesh for a
   320x240 perspective view in a static buffer, remap a GREY camera frame
   band by band, and checksum the result. */
#ifndef FIRMWARE_PIPELINE_H
#define FIRMWARE_PIPELINE_H

#include <stddef.h>
#include <stdint.h>

#define VIEW_WIDTH  320u
#define VIEW_HEIGHT 240u
#define VIEW_FOV_DEG 100.0f
#define MESH_GRID_LOG2 4u
#define BAND_ROWS 16u
/* Largest camera frame the static frame buffer holds (the example camera is
   748x480). */
#define MAX_FRAME_BYTES (800u * 600u)

typedef struct pipeline_result {
    int error;               /* AXC_OK or the first AXC_E_* code */
    const char *step;        /* which step failed */
    uint32_t mesh_crc;       /* CRC-32 of the mesh entries */
    uint32_t view_crc;       /* CRC-32 of the remapped 320x240 frame */
    uint32_t mesh_bytes;     /* bytes of the mesh */
    uint32_t static_bytes;   /* all static buffers of the pipeline */
} pipeline_result;

/* Runs the whole pipeline on the parameter-file image params[0..size). */
void pipeline_run(const void *params, size_t size, pipeline_result *result);

#endif
