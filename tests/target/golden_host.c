/* Golden vectors on the host: the reference the Cortex-M4F image must match. */
#include <stdio.h>

#include "golden.h"

static void write_stdout(const char *buf, size_t len) { (void)fwrite(buf, 1u, len, stdout); }

int main(void)
{
    const int failures = golden_run_all(write_stdout);
    return (failures == 0) ? 0 : 1;
}
