/*
 * ARM semihosting (the "bkpt 0xAB" calls a debugger or QEMU services).
 * Used only by the test image; a board without a debugger would stop on
 * the breakpoint, so the product image never links this.
 */
#ifndef SATMD_SEMIHOST_H
#define SATMD_SEMIHOST_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

/* Write len bytes to the host's standard output (":tt" opened for writing). */
void semihost_write(const char *buf, size_t len);

/* Open a host file for reading (path of len characters); -1 on failure. */
int32_t semihost_open_read(const char *path, size_t len);

/* Create or truncate a host file for writing, binary (path of len characters);
 * -1 on failure. */
int32_t semihost_open_write(const char *path, size_t len);

/* Write len bytes to an open host file; true when all were written. */
bool semihost_write_file(int32_t handle, const void *buf, size_t len);

/* Close a host file; true on success. */
bool semihost_close(int32_t handle);

/* Read up to len bytes; the number read (0 at the end of the file). */
size_t semihost_read(int32_t handle, void *buf, size_t len);

/* End the program; QEMU returns code as its exit status (SYS_EXIT_EXTENDED). */
void semihost_exit(int code) __attribute__((noreturn));

#endif /* SATMD_SEMIHOST_H */
