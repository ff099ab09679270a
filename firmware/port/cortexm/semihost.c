#include "semihost.h"

#include <stdint.h>

enum {
    SH_SYS_OPEN = 0x01,
    SH_SYS_CLOSE = 0x02,
    SH_SYS_WRITE = 0x05,
    SH_SYS_READ = 0x06,
    SH_SYS_EXIT = 0x18,
    SH_SYS_EXIT_EXTENDED = 0x20,
    SH_OPEN_MODE_R = 0, /* fopen "r" */
    SH_OPEN_MODE_W = 4, /* fopen "w" */
    SH_OPEN_MODE_WB = 5, /* fopen "wb" */
    SH_ADP_STOPPED_APPLICATION_EXIT = 0x20026
};

static int32_t semihost_call(int32_t op, const void *arg)
{
    register int32_t r0 __asm__("r0") = op;
    register const void *r1 __asm__("r1") = arg;
    __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
    return r0;
}

static int32_t stdout_handle = -1;

void semihost_write(const char *buf, size_t len)
{
    if (stdout_handle < 0) {
        static const char tt[] = ":tt";
        const uint32_t open_args[3] = {(uint32_t)(uintptr_t)tt, SH_OPEN_MODE_W, 3u};
        stdout_handle = semihost_call(SH_SYS_OPEN, open_args);
    }
    const uint32_t write_args[3] = {(uint32_t)stdout_handle, (uint32_t)(uintptr_t)buf,
                                    (uint32_t)len};
    (void)semihost_call(SH_SYS_WRITE, write_args);
}

int32_t semihost_open_read(const char *path, size_t len)
{
    const uint32_t args[3] = {(uint32_t)(uintptr_t)path, SH_OPEN_MODE_R, (uint32_t)len};
    return semihost_call(SH_SYS_OPEN, args);
}

int32_t semihost_open_write(const char *path, size_t len)
{
    const uint32_t args[3] = {(uint32_t)(uintptr_t)path, SH_OPEN_MODE_WB, (uint32_t)len};
    return semihost_call(SH_SYS_OPEN, args);
}

bool semihost_write_file(int32_t handle, const void *buf, size_t len)
{
    const uint32_t args[3] = {(uint32_t)handle, (uint32_t)(uintptr_t)buf, (uint32_t)len};
    return semihost_call(SH_SYS_WRITE, args) == 0; /* bytes NOT written */
}

bool semihost_close(int32_t handle)
{
    const uint32_t args[1] = {(uint32_t)handle};
    return semihost_call(SH_SYS_CLOSE, args) == 0;
}

size_t semihost_read(int32_t handle, void *buf, size_t len)
{
    const uint32_t args[3] = {(uint32_t)handle, (uint32_t)(uintptr_t)buf, (uint32_t)len};
    const int32_t left = semihost_call(SH_SYS_READ, args); /* bytes NOT read */
    return ((left < 0) || ((size_t)left > len)) ? 0u : (len - (size_t)left);
}

void semihost_exit(int code)
{
    const uint32_t args[2] = {SH_ADP_STOPPED_APPLICATION_EXIT, (uint32_t)code};
    (void)semihost_call(SH_SYS_EXIT_EXTENDED, args);
    /* Older hosts without the extended call: plain exit, status lost. */
    (void)semihost_call(SH_SYS_EXIT, (const void *)(uintptr_t)SH_ADP_STOPPED_APPLICATION_EXIT);
    for (;;) {
    }
}
