/* Built from local idf_component.yml dependencies: blinker (which brings helper), the host's
 * protocol_examples_common and env_caps; only_c3 and future are left out by their rules. */
#include <stdio.h>
#include "blinker.h"
#include "protocol_examples_common.h"

void app_main(void) {
    printf("gpio range: %d..%d (out %d)\n", CONFIG_ENV_GPIO_RANGE_MIN, CONFIG_ENV_GPIO_RANGE_MAX,
           CONFIG_ENV_GPIO_OUT_RANGE_MAX);
    printf("led gpio: %d\n", CONFIG_APP_LED_GPIO);
    printf("blinker: %d\n", blinker_period_ms());
#ifdef CONFIG_EXAMPLE_CONNECT_WIFI
    printf("example_connect: wifi\n");
#endif
}
