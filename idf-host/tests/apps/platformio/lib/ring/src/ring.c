#include "ring.h"
#include "app.h"
static int items[RING_SIZE];
static int next;
void ring_push(int v) { items[next++ % RING_SIZE] = v; }
int ring_sum(void) {
    int s = 0;
    for (int i = 0; i < RING_SIZE; i++) s += items[i];
    return s;
}
