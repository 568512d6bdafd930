/* User event loops (esp_event.h: esp_event_loop_create, _run, _delete, esp_event_post_to,
 * esp_event_handler_(instance_)register_with / unregister_with) after ESP-IDF 5.x's
 * components/esp_event/esp_event.c: a queue of posts (each with its own copy of the data), a
 * recursive mutex, and handlers kept as ESP-IDF keeps them — loop nodes holding loop-level
 * handlers (any base, any id) and base nodes, base nodes holding base-level handlers (any id) and
 * id nodes — so a post runs the handlers in ESP-IDF's order: per loop node its loop-level ones,
 * then per base node of the post's base its base-level ones and those of the post's id. A loop made
 * with a task_name runs in a task of its own (esp_event_loop_run with portMAX_DELAY, forever);
 * without one the app calls esp_event_loop_run. A post from the task running the loop does not
 * wait for room in the queue. The default loop (wifi.c) is separate and unchanged. */
#include <stdlib.h>
#include <string.h>
#include "hil_drivers.h"
#include "esp_event.h"
#include "esp_log.h"
#include "freertos/semphr.h"
#include "freertos/task.h"

static const char *TAG = "event";

struct handler_node {
    esp_event_handler_t handler;
    void *arg;
    struct handler_node *next;
};

struct id_node {
    int32_t id;
    struct handler_node *handlers;
    struct id_node *next;
};

struct base_node {
    esp_event_base_t base;
    struct handler_node *handlers; /* any id of this base */
    struct id_node *id_nodes;
    struct base_node *next;
};

struct loop_node {
    struct handler_node *handlers; /* any base, any id */
    struct base_node *base_nodes;
    struct loop_node *next;
};

struct event_loop {
    QueueHandle_t queue;
    SemaphoreHandle_t mutex;
    TaskHandle_t task;         /* the loop's own task, or NULL */
    TaskHandle_t running_task; /* the task inside esp_event_loop_run */
    struct loop_node *loop_nodes;
};

struct post {
    esp_event_base_t base;
    int32_t id;
    void *data;
};

/* The last element of a singly linked list (`next` first in none of them: by macro). */
#define LAST(head, type)                                   \
    ({                                                     \
        type *last_ = (head);                              \
        while (last_ && last_->next) last_ = last_->next; \
        last_;                                             \
    })

/* handler_instances_add: appended; a plain (legacy) registration of a handler already there
 * updates its argument instead. */
static esp_err_t add_handler(struct handler_node **list, esp_event_handler_t fn, void *arg, void **instance,
                             bool legacy) {
    if (legacy) {
        for (struct handler_node *it = *list; it; it = it->next) {
            if (it->handler == fn) {
                it->arg = arg;
                ESP_LOGW(TAG, "handler already registered, overwriting");
                return ESP_OK;
            }
        }
    }
    struct handler_node *h = calloc(1, sizeof *h);
    if (!h) return ESP_ERR_NO_MEM;
    h->handler = fn;
    h->arg = arg;
    struct handler_node *last = LAST(*list, struct handler_node);
    if (last) last->next = h;
    else *list = h;
    if (instance) *instance = h;
    return ESP_OK;
}

static esp_err_t base_node_add(struct base_node *b, int32_t id, esp_event_handler_t fn, void *arg, void **instance,
                               bool legacy) {
    if (id == ESP_EVENT_ANY_ID) return add_handler(&b->handlers, fn, arg, instance, legacy);
    struct id_node *node = NULL;
    for (struct id_node *it = b->id_nodes; it; it = it->next)
        if (it->id == id) node = it;
    if (!node) {
        node = calloc(1, sizeof *node);
        if (!node) return ESP_ERR_NO_MEM;
        node->id = id;
        esp_err_t err = add_handler(&node->handlers, fn, arg, instance, legacy);
        if (err != ESP_OK) {
            free(node);
            return err;
        }
        struct id_node *last = LAST(b->id_nodes, struct id_node);
        if (last) last->next = node;
        else b->id_nodes = node;
        return ESP_OK;
    }
    return add_handler(&node->handlers, fn, arg, instance, legacy);
}

/* loop_node_add_handler: a base-level handler after id-level ones of its base (or of the last base)
 * starts a new base node, so the order of registration is kept. */
static esp_err_t loop_node_add(struct loop_node *l, esp_event_base_t base, int32_t id, esp_event_handler_t fn,
                               void *arg, void **instance, bool legacy) {
    if (base == ESP_EVENT_ANY_BASE) return add_handler(&l->handlers, fn, arg, instance, legacy);
    struct base_node *node = NULL, *last = NULL;
    for (struct base_node *it = l->base_nodes; it; it = it->next) {
        if (it->base == base) node = it;
        last = it;
    }
    if (!last || !node || (node->id_nodes && id == ESP_EVENT_ANY_ID) ||
        (last->base != base && last->id_nodes && id == ESP_EVENT_ANY_ID)) {
        node = calloc(1, sizeof *node);
        if (!node) return ESP_ERR_NO_MEM;
        node->base = base;
        esp_err_t err = base_node_add(node, id, fn, arg, instance, legacy);
        if (err != ESP_OK) {
            free(node);
            return err;
        }
        if (last) last->next = node;
        else l->base_nodes = node;
        return ESP_OK;
    }
    return base_node_add(node, id, fn, arg, instance, legacy);
}

static esp_err_t register_with(esp_event_loop_handle_t handle, esp_event_base_t base, int32_t id,
                               esp_event_handler_t fn, void *arg, void **instance, bool legacy) {
    struct event_loop *loop = handle;
    if (!loop || !fn) return ESP_ERR_INVALID_ARG;
    if (base == ESP_EVENT_ANY_BASE && id != ESP_EVENT_ANY_ID) {
        ESP_LOGE(TAG, "registering to any event base with specific id unsupported");
        return ESP_ERR_INVALID_ARG;
    }
    xSemaphoreTakeRecursive(loop->mutex, portMAX_DELAY);
    esp_err_t err;
    struct loop_node *last = LAST(loop->loop_nodes, struct loop_node);
    bool loop_level = base == ESP_EVENT_ANY_BASE;
    if (!last || (last->base_nodes && loop_level)) {
        struct loop_node *node = calloc(1, sizeof *node);
        err = node ? loop_node_add(node, base, id, fn, arg, instance, legacy) : ESP_ERR_NO_MEM;
        if (err == ESP_OK) {
            if (last) last->next = node;
            else loop->loop_nodes = node;
        } else {
            free(node);
        }
    } else {
        err = loop_node_add(last, base, id, fn, arg, instance, legacy);
    }
    xSemaphoreGiveRecursive(loop->mutex);
    return err;
}

/* Removes from `list` the handler `fn` (legacy) or the instance. */
static void remove_handler(struct handler_node **list, esp_event_handler_t fn, void *instance, bool legacy) {
    for (struct handler_node **p = list; *p; p = &(*p)->next) {
        struct handler_node *h = *p;
        if (legacy ? h->handler == fn : (void *)h == instance) {
            *p = h->next;
            free(h);
            return;
        }
    }
}

/* The handler at its level in every node, and the nodes it leaves empty. */
static esp_err_t unregister_with(esp_event_loop_handle_t handle, esp_event_base_t base, int32_t id,
                                 esp_event_handler_t fn, void *instance, bool legacy) {
    struct event_loop *loop = handle;
    if (!loop || (legacy ? !fn : !instance)) return ESP_ERR_INVALID_ARG;
    if (base == ESP_EVENT_ANY_BASE && id != ESP_EVENT_ANY_ID) {
        ESP_LOGE(TAG, "unregistering to any event base with specific id unsupported");
        return ESP_ERR_INVALID_ARG;
    }
    xSemaphoreTakeRecursive(loop->mutex, portMAX_DELAY);
    for (struct loop_node **lp = &loop->loop_nodes; *lp;) {
        struct loop_node *l = *lp;
        if (base == ESP_EVENT_ANY_BASE) remove_handler(&l->handlers, fn, instance, legacy);
        for (struct base_node **bp = &l->base_nodes; base != ESP_EVENT_ANY_BASE && *bp;) {
            struct base_node *b = *bp;
            if (b->base == base) {
                if (id == ESP_EVENT_ANY_ID) remove_handler(&b->handlers, fn, instance, legacy);
                for (struct id_node **ip = &b->id_nodes; id != ESP_EVENT_ANY_ID && *ip;) {
                    struct id_node *i = *ip;
                    if (i->id == id) remove_handler(&i->handlers, fn, instance, legacy);
                    if (!i->handlers) {
                        *ip = i->next;
                        free(i);
                    } else {
                        ip = &i->next;
                    }
                }
            }
            if (!b->handlers && !b->id_nodes) {
                *bp = b->next;
                free(b);
            } else {
                bp = &b->next;
            }
        }
        if (!l->handlers && !l->base_nodes) {
            *lp = l->next;
            free(l);
        } else {
            lp = &l->next;
        }
    }
    xSemaphoreGiveRecursive(loop->mutex);
    return ESP_OK;
}

esp_err_t esp_event_handler_register_with(esp_event_loop_handle_t loop, esp_event_base_t base, int32_t id,
                                          esp_event_handler_t fn, void *arg) {
    return register_with(loop, base, id, fn, arg, NULL, true);
}

esp_err_t esp_event_handler_instance_register_with(esp_event_loop_handle_t loop, esp_event_base_t base, int32_t id,
                                                   esp_event_handler_t fn, void *arg,
                                                   esp_event_handler_instance_t *instance) {
    return register_with(loop, base, id, fn, arg, instance, false);
}

esp_err_t esp_event_handler_unregister_with(esp_event_loop_handle_t loop, esp_event_base_t base, int32_t id,
                                            esp_event_handler_t fn) {
    return unregister_with(loop, base, id, fn, NULL, true);
}

esp_err_t esp_event_handler_instance_unregister_with(esp_event_loop_handle_t loop, esp_event_base_t base,
                                                     int32_t id, esp_event_handler_instance_t instance) {
    return unregister_with(loop, base, id, NULL, instance, false);
}

static void run_handlers(struct handler_node *h, const struct post *post) {
    while (h) {
        struct handler_node *next = h->next; /* a handler may unregister itself */
        h->handler(h->arg, post->base, post->id, post->data);
        h = next;
    }
}

esp_err_t esp_event_loop_run(esp_event_loop_handle_t handle, TickType_t ticks_to_run) {
    struct event_loop *loop = handle;
    if (!loop) return ESP_ERR_INVALID_ARG;
    struct post post;
    TickType_t marker = xTaskGetTickCount();
    int64_t remaining = ticks_to_run;
    /* as ESP-IDF: every receive may wait the whole ticks_to_run */
    while (xQueueReceive(loop->queue, &post, ticks_to_run) == pdTRUE) {
        xSemaphoreTakeRecursive(loop->mutex, portMAX_DELAY);
        loop->running_task = xTaskGetCurrentTaskHandle();
        for (struct loop_node *l = loop->loop_nodes; l; l = l->next) {
            run_handlers(l->handlers, &post);
            for (struct base_node *b = l->base_nodes; b; b = b->next) {
                if (b->base != post.base) continue;
                run_handlers(b->handlers, &post);
                for (struct id_node *i = b->id_nodes; i; i = i->next) {
                    if (i->id == post.id) {
                        run_handlers(i->handlers, &post);
                        break;
                    }
                }
            }
        }
        free(post.data);
        if (ticks_to_run != portMAX_DELAY) {
            TickType_t end = xTaskGetTickCount();
            remaining -= (int64_t)(end - marker);
            if (remaining <= 0) {
                xSemaphoreGiveRecursive(loop->mutex);
                break;
            }
            marker = end;
        }
        loop->running_task = NULL;
        xSemaphoreGiveRecursive(loop->mutex);
    }
    return ESP_OK;
}

static void loop_task(void *arg) {
    for (;;) esp_event_loop_run(arg, portMAX_DELAY);
}

esp_err_t esp_event_loop_create(const esp_event_loop_args_t *args, esp_event_loop_handle_t *out) {
    if (!args) {
        ESP_LOGE(TAG, "event_loop_args was NULL");
        return ESP_ERR_INVALID_ARG;
    }
    if (!out) {
        ESP_LOGE(TAG, "event_loop was NULL");
        return ESP_ERR_INVALID_ARG;
    }
    struct event_loop *loop = calloc(1, sizeof *loop);
    if (!loop) return ESP_ERR_NO_MEM;
    loop->queue = xQueueCreate((UBaseType_t)args->queue_size, sizeof(struct post));
    loop->mutex = xSemaphoreCreateRecursiveMutex();
    if (!loop->queue || !loop->mutex) {
        ESP_LOGE(TAG, "create event loop queue failed");
        vQueueDelete(loop->queue);
        vSemaphoreDelete(loop->mutex);
        free(loop);
        return ESP_ERR_NO_MEM;
    }
    *out = loop;
    if (args->task_name &&
        xTaskCreatePinnedToCore(loop_task, args->task_name, args->task_stack_size, loop, args->task_priority,
                                &loop->task, args->task_core_id) != pdPASS) {
        ESP_LOGE(TAG, "create task for loop failed");
        vQueueDelete(loop->queue);
        vSemaphoreDelete(loop->mutex);
        free(loop);
        return ESP_FAIL;
    }
    return ESP_OK;
}

esp_err_t esp_event_loop_delete(esp_event_loop_handle_t handle) {
    struct event_loop *loop = handle;
    if (!loop) return ESP_ERR_INVALID_ARG;
    xSemaphoreTakeRecursive(loop->mutex, portMAX_DELAY);
    if (loop->task) vTaskDelete(loop->task);
    for (struct loop_node *l = loop->loop_nodes, *ln; l; l = ln) {
        ln = l->next;
        for (struct handler_node *h = l->handlers, *hn; h; h = hn) hn = h->next, free(h);
        for (struct base_node *b = l->base_nodes, *bn; b; b = bn) {
            bn = b->next;
            for (struct handler_node *h = b->handlers, *hn; h; h = hn) hn = h->next, free(h);
            for (struct id_node *i = b->id_nodes, *in; i; i = in) {
                in = i->next;
                for (struct handler_node *h = i->handlers, *hn; h; h = hn) hn = h->next, free(h);
                free(i);
            }
            free(b);
        }
        free(l);
    }
    struct post post;
    while (xQueueReceive(loop->queue, &post, 0) == pdTRUE) free(post.data);
    vQueueDelete(loop->queue);
    SemaphoreHandle_t mutex = loop->mutex;
    free(loop);
    xSemaphoreGiveRecursive(mutex);
    vSemaphoreDelete(mutex);
    return ESP_OK;
}

esp_err_t esp_event_post_to(esp_event_loop_handle_t handle, esp_event_base_t base, int32_t id, const void *data,
                            size_t size, TickType_t ticks_to_wait) {
    struct event_loop *loop = handle;
    if (!loop || base == ESP_EVENT_ANY_BASE || id == ESP_EVENT_ANY_ID) return ESP_ERR_INVALID_ARG;
    struct post post = {.base = base, .id = id};
    if (data && size) {
        post.data = calloc(1, size);
        if (!post.data) return ESP_ERR_NO_MEM;
        memcpy(post.data, data, size);
    }
    BaseType_t sent = pdFALSE;
    TaskHandle_t self = xTaskGetCurrentTaskHandle();
    if (!loop->task) {
        if (xSemaphoreTakeRecursive(loop->mutex, ticks_to_wait) == pdTRUE) {
            bool running_it = loop->running_task == self;
            xSemaphoreGiveRecursive(loop->mutex);
            sent = xQueueSendToBack(loop->queue, &post, running_it ? 0 : ticks_to_wait);
        }
    } else {
        sent = xQueueSendToBack(loop->queue, &post, loop->task == self ? 0 : ticks_to_wait);
    }
    if (sent != pdTRUE) {
        free(post.data);
        return ESP_ERR_TIMEOUT;
    }
    return ESP_OK;
}
