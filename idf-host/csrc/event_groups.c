/* FreeRTOS's event groups (event_groups.h): 24 bits a task waits on, for any or all of them; the
 * setter satisfies each waiter atomically (and clears its bits when it asked so), as FreeRTOS does,
 * readying the waiters in task order. */
#include <stdlib.h>
#include "hil_task.h"
#include "freertos/event_groups.h"

struct EventGroupDef_t {
    EventBits_t bits;
};

#define EVENT_BITS_MASK 0x00ffffffu

EventGroupHandle_t xEventGroupCreate(void) { return calloc(1, sizeof(struct EventGroupDef_t)); }
void vEventGroupDelete(EventGroupHandle_t g) { free(g); }

static bool bits_met(EventBits_t have, EventBits_t want, bool all) {
    return all ? (have & want) == want : (have & want) != 0;
}

EventBits_t xEventGroupSetBits(EventGroupHandle_t g, EventBits_t bits) {
    hil_lock();
    g->bits |= bits & EVENT_BITS_MASK;
    EventBits_t to_clear = 0;
    for (struct tskTaskControlBlock *t = hil_tasks; t; t = t->next) {
        if (t->state != TASK_BLOCKED || t->waiting_on != g) continue;
        if (!bits_met(g->bits, t->wait_bits, t->wait_all)) continue;
        t->wait_satisfied = true;
        t->wait_result = g->bits;
        if (t->wait_clear) to_clear |= t->wait_bits;
        hil_task_ready_locked(t);
    }
    g->bits &= ~to_clear;
    EventBits_t now = g->bits;
    hil_preempt_locked();
    hil_unlock();
    return now;
}

EventBits_t xEventGroupClearBits(EventGroupHandle_t g, EventBits_t bits) {
    hil_lock();
    EventBits_t before = g->bits;
    g->bits &= ~bits;
    hil_unlock();
    return before;
}

EventBits_t xEventGroupGetBits(EventGroupHandle_t g) {
    hil_lock();
    EventBits_t b = g->bits;
    hil_unlock();
    return b;
}

EventBits_t xEventGroupWaitBits(EventGroupHandle_t g, EventBits_t bits, BaseType_t clear_on_exit,
                                BaseType_t wait_for_all, TickType_t ticks) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    hil_lock();
    EventBits_t result;
    if (bits_met(g->bits, bits, wait_for_all)) {
        result = g->bits;
        if (clear_on_exit) g->bits &= ~bits;
    } else if (ticks == 0 || !hil_self) {
        result = g->bits;
    } else {
        hil_self->wait_bits = bits;
        hil_self->wait_all = wait_for_all;
        hil_self->wait_clear = clear_on_exit;
        hil_self->wait_satisfied = false;
        hil_wait_locked(g, deadline);
        result = hil_self->wait_satisfied ? hil_self->wait_result : g->bits;
    }
    hil_unlock();
    return result;
}

EventBits_t xEventGroupSync(EventGroupHandle_t g, EventBits_t set, EventBits_t wait, TickType_t ticks) {
    xEventGroupSetBits(g, set);
    return xEventGroupWaitBits(g, wait, pdTRUE, pdTRUE, ticks);
}
