/* FreeRTOS's queues (queue.h) and, as FreeRTOS builds them on queues, its semaphores and mutexes
 * (semphr.h) and queue sets: a ring of items under the scheduler's lock; a full queue blocks
 * senders, an empty one receivers, each until the other side makes room or brings an item (or the
 * timeout). A queue set is a queue of member handles: as FreeRTOS 10.5.1's
 * prvNotifyQueueSetContainer, each item a member receives (a semaphore's give) posts the member's
 * handle to its set, but an overwrite of a queue that already held an item does not. */
#include <stdlib.h>
#include <string.h>
#include "hil_kernel.h"
#include "freertos/semphr.h"

struct QueueDefinition {
    UBaseType_t length, item_size;
    UBaseType_t count, head; /* ring of `length` items starting at `head` */
    uint8_t *storage;
    int kind; /* -1: queue; else HIL_SEM_* */
    TaskHandle_t holder;
    UBaseType_t recursion;
    struct QueueDefinition *set; /* the queue set it is a member of, or NULL */
    /* waiters block on &q->count (data or tokens) or &q->head (space) */
};

static QueueHandle_t queue_new(UBaseType_t length, UBaseType_t item_size, int kind) {
    struct QueueDefinition *q = calloc(1, sizeof *q);
    if (!q) return NULL;
    q->length = length;
    q->item_size = item_size;
    q->kind = kind;
    if (item_size > 0) {
        q->storage = calloc(length, item_size);
        if (!q->storage) {
            free(q);
            return NULL;
        }
    }
    return q;
}

QueueHandle_t xQueueCreate(UBaseType_t length, UBaseType_t item_size) {
    if (length == 0) return NULL;
    return queue_new(length, item_size, -1);
}

void vQueueDelete(QueueHandle_t q) {
    if (!q) return;
    free(q->storage);
    free(q);
}

static void queue_put(QueueHandle_t q, const void *item, BaseType_t position) {
    UBaseType_t previous = q->count;
    if (position == queueOVERWRITE && q->count == q->length) q->count = 0;
    if (q->item_size > 0) {
        UBaseType_t slot;
        if (position == queueSEND_TO_FRONT) {
            q->head = (q->head + q->length - 1) % q->length;
            slot = q->head;
        } else {
            slot = (q->head + q->count) % q->length;
        }
        memcpy(q->storage + (size_t)slot * q->item_size, item, q->item_size);
    }
    q->count++;
    hil_ready_waiters_locked(&q->count);
    /* a full set: FreeRTOS asserts (the set must be as long as its members together) */
    if (q->set && !(position == queueOVERWRITE && previous != 0) && q->set->count < q->set->length)
        queue_put(q->set, &q, queueSEND_TO_BACK);
}

BaseType_t xQueueGenericSend(QueueHandle_t q, const void *item, TickType_t ticks, BaseType_t position) {
    uint64_t deadline = hil_ticks_deadline_ns(ticks);
    BaseType_t sent = pdFALSE;
    hil_lock();
    for (;;) {
        if (q->count < q->length || position == queueOVERWRITE) {
            queue_put(q, item, position);
            sent = pdTRUE;
            break;
        }
        if (ticks == 0 || !xTaskGetCurrentTaskHandle() || !hil_wait_locked(&q->head, deadline)) break;
    }
    if (sent) hil_preempt_locked();
    hil_unlock();
    return sent;
}

/* Takes (or, without `remove`, copies) the front item, waiting until `deadline` (run time) unless
 * `wait` is false; a NULL `buffer` copies nothing. */
static BaseType_t queue_take_until(QueueHandle_t q, void *buffer, bool wait, uint64_t deadline, bool remove) {
    BaseType_t got = pdFALSE;
    hil_lock();
    for (;;) {
        if (q->count > 0) {
            if (q->item_size > 0 && buffer) memcpy(buffer, q->storage + (size_t)q->head * q->item_size, q->item_size);
            if (remove) {
                q->head = (q->head + 1) % q->length;
                q->count--;
                hil_ready_waiters_locked(&q->head);
            }
            got = pdTRUE;
            break;
        }
        if (!wait || !xTaskGetCurrentTaskHandle() || !hil_wait_locked(&q->count, deadline)) break;
    }
    if (got) hil_preempt_locked();
    hil_unlock();
    return got;
}

static BaseType_t queue_take(QueueHandle_t q, void *buffer, TickType_t ticks, bool remove) {
    return queue_take_until(q, buffer, ticks != 0, hil_ticks_deadline_ns(ticks), remove);
}

BaseType_t hil_queue_wait_until(QueueHandle_t q, uint64_t deadline_ns) {
    return queue_take_until(q, NULL, true, deadline_ns, false);
}

bool hil_queue_send_locked(QueueHandle_t q, const void *item) {
    if (q->count >= q->length) return false;
    queue_put(q, item, queueSEND_TO_BACK);
    return true;
}

BaseType_t xQueueReceive(QueueHandle_t q, void *buffer, TickType_t ticks) { return queue_take(q, buffer, ticks, true); }
BaseType_t xQueuePeek(QueueHandle_t q, void *buffer, TickType_t ticks) { return queue_take(q, buffer, ticks, false); }

UBaseType_t uxQueueMessagesWaiting(QueueHandle_t q) {
    hil_lock();
    UBaseType_t n = q->count;
    hil_unlock();
    return n;
}

UBaseType_t uxQueueSpacesAvailable(QueueHandle_t q) {
    hil_lock();
    UBaseType_t n = q->length - q->count;
    hil_unlock();
    return n;
}

BaseType_t xQueueReset(QueueHandle_t q) {
    hil_lock();
    q->count = 0;
    q->head = 0;
    hil_ready_waiters_locked(&q->head);
    hil_preempt_locked();
    hil_unlock();
    return pdPASS;
}

QueueHandle_t hil_semaphore_create(UBaseType_t max_count, UBaseType_t initial_count, int kind) {
    if (max_count == 0 || initial_count > max_count) return NULL;
    QueueHandle_t q = queue_new(max_count, 0, kind);
    if (q) q->count = initial_count;
    return q;
}

BaseType_t hil_semaphore_take(QueueHandle_t q, TickType_t ticks, bool recursive) {
    if (recursive && q->kind == HIL_SEM_RECURSIVE_MUTEX) {
        hil_lock();
        TaskHandle_t self = xTaskGetCurrentTaskHandle();
        bool mine = q->holder == self && self;
        if (mine) q->recursion++;
        hil_unlock();
        if (mine) return pdTRUE;
    }
    BaseType_t got = queue_take(q, NULL, ticks, true);
    if (got && q->kind != HIL_SEM_COUNTING) {
        hil_lock();
        q->holder = xTaskGetCurrentTaskHandle();
        q->recursion = 1;
        hil_unlock();
    }
    return got;
}

BaseType_t hil_semaphore_give(QueueHandle_t q, bool recursive) {
    if (q->kind != HIL_SEM_COUNTING) {
        hil_lock();
        bool mine = q->holder == xTaskGetCurrentTaskHandle();
        bool still_held = mine && recursive && q->recursion > 1;
        if (still_held) q->recursion--;
        else if (mine) q->holder = NULL;
        hil_unlock();
        if (!mine) return pdFALSE;
        if (still_held) return pdTRUE;
    }
    return xQueueGenericSend(q, NULL, 0, queueSEND_TO_BACK);
}

UBaseType_t hil_semaphore_count(QueueHandle_t q) { return uxQueueMessagesWaiting(q); }

TaskHandle_t hil_semaphore_holder(QueueHandle_t q) {
    hil_lock();
    TaskHandle_t h = q->holder;
    hil_unlock();
    return h;
}


/* ---- queue sets ---- */

QueueSetHandle_t xQueueCreateSet(UBaseType_t length) { return xQueueCreate(length, sizeof(QueueHandle_t)); }

/* A member must be empty and in no other set. */
BaseType_t xQueueAddToSet(QueueSetMemberHandle_t member, QueueSetHandle_t set) {
    hil_lock();
    BaseType_t ok = member->set == NULL && member->count == 0 ? pdPASS : pdFAIL;
    if (ok) member->set = set;
    hil_unlock();
    return ok;
}

BaseType_t xQueueRemoveFromSet(QueueSetMemberHandle_t member, QueueSetHandle_t set) {
    hil_lock();
    BaseType_t ok = member->set == set && member->count == 0 ? pdPASS : pdFAIL;
    if (ok) member->set = NULL;
    hil_unlock();
    return ok;
}

QueueSetMemberHandle_t xQueueSelectFromSet(QueueSetHandle_t set, TickType_t ticks) {
    QueueSetMemberHandle_t member = NULL;
    xQueueReceive(set, &member, ticks);
    return member;
}
