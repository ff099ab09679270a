/*
 * ARM semihosting (the "bkpt 0xAB" calls a debugger or QEMU services).
 * Used only by the test image; a board without a debugger would stop on
 * the breakpoint, so the product image never links this.
 */
#ifndef SATMD_SEMIHOST_H
#define SATMD_SEMIHOST_H

#include <stddef.h>

/* Write len bytes to the host's standard output (":tt" opened for writing). */
void semihost_write(const char *buf, size_t len);

/* End the program; QEMU returns code as its exit status (SYS_EXIT_EXTENDED). */
void semihost_exit(int code) __attribute__((noreturn));

#endif /* SATMD_SEMIHOST_H */
