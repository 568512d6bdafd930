/* The fragile example app started after a delay drawn from /dev/urandom: the same seed gives
 * another run every time (the OS's randomness is outside the rig's seed), for
 * `hil-runner run --check-determinism` to catch (hil-runner/tests/sweeps.rs). The delay is
 * 10 ms to 5 s in microseconds, on 1 ms ticks (sdkconfig.defaults): two runs start on the
 * same tick about once in 5000. */
#include <fcntl.h>
#include <stdint.h>
#include <unistd.h>
#include "protocol_examples_common.h" /* what the included app uses, named here for the build */

#define app_main fragile_app_main
#include "../../../../examples/fragile-idf-app/main/main.c"
#undef app_main

void app_main(void) {
    uint32_t noise = 0;
    int fd = open("/dev/urandom", O_RDONLY);
    if (fd >= 0) {
        if (read(fd, &noise, sizeof noise) != (int)sizeof noise) noise = 0;
        close(fd);
    }
    usleep(10000 + noise % 4990000);
    fragile_app_main();
}
