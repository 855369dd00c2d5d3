/* egl_device.c - the "egl-device" backend (context.h): a GPU's EGL device
 * through EGL_EXT_platform_device. eglQueryDevicesEXT lists the devices;
 * the first whose device extensions name EGL_EXT_device_drm or
 * EGL_NV_device_cuda (a real GPU) and not EGL_MESA_device_software is
 * taken. Without such a device it fails at once (so "auto" goes on). */
#include <EGL/egl.h>
#include <EGL/eglext.h>

#include "context.h"
#include "ug.h"

static EGLDeviceEXT find_device(char *err)
{
    const char *cext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
    if (!plat_egl_has_ext(cext, "EGL_EXT_device_enumeration") && !plat_egl_has_ext(cext, "EGL_EXT_device_base")) {
        ug_errf(err, "EGL_EXT_device_enumeration not supported");
        return EGL_NO_DEVICE_EXT;
    }
    if (!plat_egl_has_ext(cext, "EGL_EXT_platform_device")) {
        ug_errf(err, "EGL_EXT_platform_device not supported");
        return EGL_NO_DEVICE_EXT;
    }
    PFNEGLQUERYDEVICESEXTPROC query_devices = (PFNEGLQUERYDEVICESEXTPROC)eglGetProcAddress("eglQueryDevicesEXT");
    PFNEGLQUERYDEVICESTRINGEXTPROC query_string =
        (PFNEGLQUERYDEVICESTRINGEXTPROC)eglGetProcAddress("eglQueryDeviceStringEXT");
    if (!query_devices || !query_string) {
        ug_errf(err, "eglQueryDevicesEXT not available");
        return EGL_NO_DEVICE_EXT;
    }
    EGLDeviceEXT devs[16];
    EGLint n = 0;
    if (!query_devices(16, devs, &n) || n <= 0) {
        ug_errf(err, "no EGL devices");
        return EGL_NO_DEVICE_EXT;
    }
    for (EGLint i = 0; i < n; i++) {
        const char *dext = query_string(devs[i], EGL_EXTENSIONS);
        if (plat_egl_has_ext(dext, "EGL_MESA_device_software"))
            continue;
        if (plat_egl_has_ext(dext, "EGL_EXT_device_drm") || plat_egl_has_ext(dext, "EGL_NV_device_cuda"))
            return devs[i];
    }
    ug_errf(err, "%d EGL device(s), none of them a hardware (DRM) device", (int)n);
    return EGL_NO_DEVICE_EXT;
}

int plat_egl_device_start(plat_gl *gl, char *label, size_t label_size, char *err)
{
    EGLDeviceEXT dev = find_device(err);
    if (dev == EGL_NO_DEVICE_EXT)
        return -1;
    return plat_egl_start(gl, EGL_PLATFORM_DEVICE_EXT, dev, "EGL device", label, label_size, err);
}
