/*
 * satmd host I/O: SIGINT and SIGTERM as a file descriptor, so that a poll loop
 * never misses one (satmd-ctrl, satmd-logger). The signals are blocked for the
 * whole process (call before creating threads: they inherit the mask) and
 * queue on a non-blocking, close-on-exec signalfd until read.
 */
#ifndef SATMD_STOP_SIGNALS_H
#define SATMD_STOP_SIGNALS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Block SIGINT and SIGTERM and return a signalfd for them; -1 on failure (errno). */
int stop_signals_open(void);

/* The number of the signal queued on fd (SIGINT, SIGTERM), 0 when none. */
int stop_signals_read(int fd);

#ifdef __cplusplus
}
#endif

#endif
