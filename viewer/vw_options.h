/*
 * vw_options.h - the viewer's command line (understory-viewer --help).
 */
#ifndef VW_OPTIONS_H
#define VW_OPTIONS_H

#include <stdint.h>
#include <stdio.h>

typedef struct vw_options {
    const char *server;      /* --server URL (http://127.0.0.1:8080) */
    uint32_t seed;           /* --seed N (13) */
    const char *map;         /* --map ID, or FILE.png with --local (default) */
    const char *recipe;      /* --recipe ID, or FILE.json with --local (default) */
    int local;               /* --local: generate in-process, local assets */
    const char *textures;    /* --textures DIR (local assets only) */
    const char *assets;      /* --assets ID: an asset pack on the server (server mode only) */
    const char *screenshot;  /* --screenshot FILE: render, write PNG, exit */
    int window_readback;     /* --window-readback: screenshot of the window's framebuffer */
    int frames;              /* --frames N (1): frames drawn before the screenshot */
    int width, height;       /* --width/--height (1280 x 720) */
    float t;                 /* --t T (0): bob time; frozen in screenshot mode */
    int have_t;
    int bob;                 /* --no-bob clears it (1) */
    int ao;                  /* ambient occlusion; --no-ao clears it (1) */
    int have_eye, have_target, have_fov;
    float eye[3], target[3], fov;  /* --eye x,y,z --target x,y,z --fov DEG */
    int retries;             /* --retries N (2): screenshot mode retries */
    double retry_delay;      /* --retry-delay S (1.0 s between screenshot retries) */
    double timeout;          /* --timeout S (60): per HTTP request */
    const char *context;     /* --context auto|native|egl (auto: native, then EGL) */
    int msaa;                /* --msaa N (0 = renderer default) */
    const char *keys;        /* --keys K1,K2,..: keys pressed one per frame once loaded (tests) */
    int quit_after;          /* --quit-after N: interactive mode quits after N frames (0 = never) */
    /* world mode (--world, vw_world.h) */
    int world;               /* --world */
    double at[3];            /* --at X,Y[,Z]: world metres (7.5, 7.5; z from the ground when walking) */
    int have_at_z;
    double yaw, pitch;       /* --yaw DEG (90: looking +y), --pitch DEG (-7) */
    int fly;                 /* --fly: start flying (default walking) */
    double view, lod;        /* --view M (160), --lod M (8) */
    int max_tiles;           /* --tiles N (96) */
    double max_mb;           /* --mb N (128) */
} vw_options;

/* Parse argv. Returns 0 ok, 1 when --help/--version was handled (exit 0),
 * 2 on a usage error (message printed to stderr). */
int vw_options_parse(vw_options *o, int argc, char **argv);
void vw_options_usage(FILE *f);

#endif
