#include <stdio.h>
#include "app.h"
#include "ring.h"

void app_main(void) {
    for (int i = 1; i <= 6; i++) ring_push(i);
    printf("agent %d of %s: ring sum %d\n", AGENT_ID, LAB, ring_sum());
}
