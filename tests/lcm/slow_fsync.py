"""An LD_PRELOAD shim that makes satmd-ctrl's every fsync late, as on a disk busy with a
build beside: what a SAVE's write must not hold the real-time loop for (tests/lcm/
test_live_stop.py over LCM; over CAN the VM's configuration step, tests/can/vcan_config.py,
with the shim built by tests/can/vcan_run.py). Built with the system's cc; nothing traces
the loop.

    env, marks = slow_fsync_env(env, tmp_path, delay_us=300000)
"""

import os
import subprocess

SLOW_FSYNC_C = r"""
#define _GNU_SOURCE
#include <dlfcn.h>
#include <fcntl.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
extern char *program_invocation_short_name;
/* satmd-ctrl's fsync, SATMD_TEST_FSYNC_DELAY_US late, each one marked in
   SATMD_TEST_FSYNC_MARK; every other program's as it is */
int fsync(int fd)
{
    static int (*real)(int);
    if (real == NULL)
        real = (int (*)(int))dlsym(RTLD_NEXT, "fsync");
    const char *us = getenv("SATMD_TEST_FSYNC_DELAY_US");
    if (us != NULL && strcmp(program_invocation_short_name, "satmd-ctrl") == 0) {
        const long v = atol(us);
        const struct timespec ts = {v / 1000000, (v % 1000000) * 1000};
        nanosleep(&ts, NULL);
        const char *mark = getenv("SATMD_TEST_FSYNC_MARK");
        const int m = mark != NULL ? open(mark, O_WRONLY | O_CREAT | O_APPEND, 0644) : -1;
        if (m >= 0) {
            (void)write(m, "fsync delayed\n", 14);
            close(m);
        }
    }
    return real(fd);
}
"""


def build(directory) -> str:
    """The shim, built into directory (glibc 2.34 on: dlsym is libc's, so no libdl to
    carry into the VM's image); its path."""
    src, so = os.path.join(directory, "slow_fsync.c"), os.path.join(directory, "slow_fsync.so")
    with open(src, "w") as f:
        f.write(SLOW_FSYNC_C)
    subprocess.run(["cc", "-shared", "-fPIC", "-O2", "-o", so, src], check=True, capture_output=True)
    return so


def preload(env, so, marks, delay_us=300000) -> dict:
    """env with the shim so preloaded: satmd-ctrl's fsync delay_us late, a line in marks each."""
    return dict(env, LD_PRELOAD=str(so), SATMD_TEST_FSYNC_DELAY_US=str(delay_us),
                SATMD_TEST_FSYNC_MARK=str(marks))


def slow_fsync_env(env, tmp_path, delay_us=300000):
    """env whose satmd-ctrl's every fsync is delay_us late, as on a disk busy with a build
    beside (the shim built in tmp_path; nothing traces the real-time loop); the marks file
    gets a line per delayed fsync."""
    marks = tmp_path / "fsync.marks"
    return preload(env, build(str(tmp_path)), marks, delay_us), marks
