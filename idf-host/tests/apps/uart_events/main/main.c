/* UART events and pattern detection on UART 2, for the rig (virtual clock) or a pty (real clock):
 * an event task (priority 10) takes the driver's queue and turns pattern-terminated input into
 * lines — '+++' first, '\n' later — which it echoes back on UART 2 with the event counts so far.
 * app_main runs one step every 50 ticks: it sets the pattern up, prompts "step N" on UART 2 (the
 * peer answers with one burst), waits 30 ticks and prints the counts. Steps: a line; two lines in
 * one burst (positions relative to the read position); data without a pattern, then the rest of
 * the line; a pattern queue with room for two, given three; '\n' as the pattern; pre/post-idle
 * guard times; a post-idle longer than the RX timeout; a ring buffer flood (BUFFER_FULL, FIFO_OVF,
 * then flush and queue reset); reception after the flush. No tick counts are printed, so the
 * output is the same on both clocks. */
#include <stdio.h>
#include <string.h>
#include "driver/uart.h"
#include "esp_err.h"
#include "freertos/FreeRTOS.h"
#include "freertos/queue.h"
#include "freertos/task.h"

#define PORT UART_NUM_2
#define RX_BUFFER 256

static QueueHandle_t events;
static volatile int pattern_len = 3;
static unsigned data_events, pattern_events, full_events, overflow_events;

static const char *event_name(uart_event_type_t type) {
    switch (type) {
    case UART_DATA: return "UART_DATA";
    case UART_PATTERN_DET: return "UART_PATTERN_DET";
    case UART_BUFFER_FULL: return "UART_BUFFER_FULL";
    case UART_FIFO_OVF: return "UART_FIFO_OVF";
    default: return "other";
    }
}

static size_t buffered(void) {
    size_t n = 0;
    uart_get_buffered_data_len(PORT, &n);
    return n;
}

/* A pattern came in: the line before it, then the pattern itself, out of the ring buffer. */
static void take_line(void) {
    int pos = uart_pattern_pop_pos(PORT);
    if (pos < 0) {
        size_t dropped = buffered();
        uart_flush_input(PORT);
        printf("pattern position lost: flushed %u bytes\n", (unsigned)dropped);
        return;
    }
    char line[RX_BUFFER + 1];
    int n = uart_read_bytes(PORT, line, (uint32_t)pos, 10);
    line[n > 0 ? n : 0] = '\0';
    char pattern[8];
    int p = uart_read_bytes(PORT, pattern, (uint32_t)pattern_len, 10);
    printf("line '%s' at %d, pattern %d bytes\n", line, pos, p);
    char echo[RX_BUFFER + 64];
    int len = snprintf(echo, sizeof echo, "echo '%s' after %u data, %u pattern events\n", line, data_events,
                       pattern_events);
    uart_write_bytes(PORT, echo, (size_t)len);
}

static void event_task(void *arg) {
    (void)arg;
    uart_event_t ev;
    for (;;) {
        if (!xQueueReceive(events, &ev, portMAX_DELAY)) continue;
        switch (ev.type) {
        case UART_DATA:
            data_events++;
            printf("event UART_DATA size %u timeout %d\n", (unsigned)ev.size, ev.timeout_flag);
            break;
        case UART_PATTERN_DET:
            pattern_events++;
            printf("event UART_PATTERN_DET size %u buffered %u next at %d\n", (unsigned)ev.size, (unsigned)buffered(),
                   uart_pattern_get_pos(PORT));
            take_line();
            break;
        case UART_BUFFER_FULL:
            full_events++;
            printf("event UART_BUFFER_FULL size %u buffered %u\n", (unsigned)ev.size, (unsigned)buffered());
            break;
        case UART_FIFO_OVF:
            overflow_events++;
            printf("event UART_FIFO_OVF\n");
            break;
        default:
            printf("event %s\n", event_name(ev.type));
            break;
        }
    }
}

static void step(TickType_t *wake, int n) {
    vTaskDelayUntil(wake, 50);
    char prompt[16];
    int len = snprintf(prompt, sizeof prompt, "step %d\n", n);
    printf("step %d\n", n);
    uart_write_bytes(PORT, prompt, (size_t)len);
    vTaskDelay(30);
}

static void counts(void) {
    printf("counts: %u data, %u pattern, %u full, %u overflow\n", data_events, pattern_events, full_events,
           overflow_events);
}

void app_main(void) {
    const uart_config_t cfg = {.baud_rate = 115200, .data_bits = UART_DATA_8_BITS, .stop_bits = UART_STOP_BITS_1};
    ESP_ERROR_CHECK(uart_driver_install(PORT, RX_BUFFER, 0, 16, &events, 0));
    ESP_ERROR_CHECK(uart_param_config(PORT, &cfg));
    printf("pop before any pattern: %d\n", uart_pattern_pop_pos(PORT));
    printf("bad pattern: %s\n", esp_err_to_name(uart_enable_pattern_det_baud_intr(PORT, '+', 3, -1, 0, 0)));
    xTaskCreate(event_task, "uart_events", 4096, NULL, 10, NULL);
    TickType_t wake = xTaskGetTickCount();

    ESP_ERROR_CHECK(uart_enable_pattern_det_baud_intr(PORT, '+', 3, 9, 0, 0));
    step(&wake, 1); /* "hello+++" */
    step(&wake, 2); /* "ab+++cd+++" */
    step(&wake, 3); /* "xyz" */
    printf("buffered after data: %u\n", (unsigned)buffered());
    step(&wake, 4); /* "w+++" */
    counts();

    ESP_ERROR_CHECK(uart_pattern_queue_reset(PORT, 3));
    step(&wake, 5); /* "a+++b+++c+++" */
    ESP_ERROR_CHECK(uart_pattern_queue_reset(PORT, 10));
    counts();

    pattern_len = 1;
    ESP_ERROR_CHECK(uart_enable_pattern_det_baud_intr(PORT, '\n', 1, 9, 0, 0));
    step(&wake, 6); /* "line one\nline two\n" */

    pattern_len = 3;
    ESP_ERROR_CHECK(uart_enable_pattern_det_baud_intr(PORT, '+', 3, 9, 20, 20));
    step(&wake, 7); /* "+++": the burst's end is the post-idle */
    step(&wake, 8); /* "x+++y": neither guard time holds */
    printf("buffered without a pattern: %u\n", (unsigned)buffered());
    uart_flush_input(PORT);

    ESP_ERROR_CHECK(uart_enable_pattern_det_baud_intr(PORT, '+', 3, 9, 500, 20));
    step(&wake, 9); /* "+++": the RX timeout (100 bit times) comes first */
    counts();

    ESP_ERROR_CHECK(uart_disable_pattern_det_intr(PORT));
    step(&wake, 10); /* 600 bytes into 256 */
    printf("held: buffered %u, events waiting %u\n", (unsigned)buffered(), (unsigned)uxQueueMessagesWaiting(events));
    uart_flush_input(PORT);
    xQueueReset(events);
    printf("flushed: buffered %u\n", (unsigned)buffered());
    step(&wake, 11); /* "again" */
    char again[16] = {0};
    int n = uart_read_bytes(PORT, again, sizeof again - 1, 0);
    printf("read %d '%s'\n", n, again);
    counts();
    printf("done\n");
    fflush(stdout);
    vTaskDelay(portMAX_DELAY);
}
