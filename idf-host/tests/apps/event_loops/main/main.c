/* User event loops as ESP-IDF 5.x's esp_event: one with a task of its own (priority 5) and one
 * without, run by app_main with esp_event_loop_run; handlers in ESP-IDF's order (loop-level, then
 * base-level, then the id's, each in registration order); instance registration and
 * unregistration; data copied at the post; a full queue times out. Lines stamped in ticks. */
#include <stdio.h>
#include <string.h>
#include "esp_event.h"
#include "esp_event_base.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"

ESP_EVENT_DEFINE_BASE(SENSOR_EVENTS);
ESP_EVENT_DEFINE_BASE(TIMER_EVENTS);
enum { SENSOR_READING, SENSOR_FAULT };

static void say(const char *what, esp_err_t err) {
    printf("%u %s: %s\n", (unsigned)xTaskGetTickCount(), what, esp_err_to_name(err));
}

static void handler(void *arg, esp_event_base_t base, int32_t id, void *data) {
    printf("%u %s in %s: %s:%d data %d\n", (unsigned)xTaskGetTickCount(), (const char *)arg,
           pcTaskGetName(NULL), base, (int)id, data ? *(int *)data : -1);
}

static void post_later(void *arg) {
    esp_event_loop_handle_t loop = arg;
    vTaskDelay(5);
    int value = 55;
    say("post from a task", esp_event_post_to(loop, TIMER_EVENTS, 9, &value, sizeof value, 0));
    vTaskDelete(NULL);
}

void app_main(void) {
    esp_event_loop_args_t with_task = {
        .queue_size = 5, .task_name = "loop_task", .task_priority = 5, .task_stack_size = 3072, .task_core_id = 0};
    esp_event_loop_handle_t tasked, plain;
    say("create with a task", esp_event_loop_create(&with_task, &tasked));
    esp_event_loop_args_t without_task = {.queue_size = 2, .task_name = NULL};
    say("create without", esp_event_loop_create(&without_task, &plain));
    say("create NULL args", esp_event_loop_create(NULL, &plain));

    /* registered out of ESP-IDF's order on purpose */
    esp_event_handler_register_with(tasked, SENSOR_EVENTS, SENSOR_READING, handler, "id handler");
    esp_event_handler_register_with(tasked, SENSOR_EVENTS, ESP_EVENT_ANY_ID, handler, "base handler");
    esp_event_handler_register_with(tasked, ESP_EVENT_ANY_BASE, ESP_EVENT_ANY_ID, handler, "any handler");
    esp_event_handler_instance_t instance;
    esp_event_handler_instance_register_with(tasked, SENSOR_EVENTS, SENSOR_READING, handler, "instance",
                                             &instance);
    say("any base, one id", esp_event_handler_register_with(tasked, ESP_EVENT_ANY_BASE, 3, handler, "x"));
    say("post ANY_ID", esp_event_post_to(tasked, SENSOR_EVENTS, ESP_EVENT_ANY_ID, NULL, 0, 0));

    int value = 7;
    /* the loop's task (5) outranks app_main (1): the post runs its handlers before returning */
    say("post reading 7", esp_event_post_to(tasked, SENSOR_EVENTS, SENSOR_READING, &value, sizeof value, 0));
    value = 8; /* the post copied the data */
    say("post fault", esp_event_post_to(tasked, SENSOR_EVENTS, SENSOR_FAULT, NULL, 0, 0));
    say("post timer", esp_event_post_to(tasked, TIMER_EVENTS, 1, &value, sizeof value, 0));
    say("unregister instance",
        esp_event_handler_instance_unregister_with(tasked, SENSOR_EVENTS, SENSOR_READING, instance));
    say("unregister base handler",
        esp_event_handler_unregister_with(tasked, SENSOR_EVENTS, ESP_EVENT_ANY_ID, handler));
    say("post reading 7 again", esp_event_post_to(tasked, SENSOR_EVENTS, SENSOR_READING, &value, sizeof value, 0));

    /* the loop without a task: posts wait in its queue (2) until app_main runs it */
    esp_event_handler_register_with(plain, TIMER_EVENTS, ESP_EVENT_ANY_ID, handler, "plain handler");
    for (int i = 1; i <= 3; i++) {
        value = i;
        say("post to the plain loop", esp_event_post_to(plain, TIMER_EVENTS, i, &value, sizeof value, 0));
    }
    xTaskCreate(post_later, "poster", 2048, plain, 2, NULL);
    say("run 20 ticks", esp_event_loop_run(plain, 20));
    say("run 0 ticks (empty)", esp_event_loop_run(plain, 0));
    say("delete plain", esp_event_loop_delete(plain));
    say("delete tasked", esp_event_loop_delete(tasked));
}
