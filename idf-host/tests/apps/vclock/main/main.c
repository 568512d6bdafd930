/* Virtual-clock checks, driven by tests/vclock.rs playing the rig. Every line starts with the tick
 * count it was printed at; on the virtual clock the whole output is exact.
 *   tick 0 : xTaskCreate of a higher-priority task runs it before returning
 *   tick 10: tasks due at one tick run by priority, FIFO and round robin among equals
 *   tick 20: a UART byte and a tick at the same instant: the higher-priority reader first
 *   tick 30: uart_read_bytes times out after exactly the ticks asked, restarted by each chunk
 *   tick 50: sockets: connect, refused connect, select and SO_RCVTIMEO timeouts, a reply
 *   then   : the clocks agree, usleep, a listener, UDP */
#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>
#include "driver/uart.h"
#include "esp_timer.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "lwip/sockets.h"

static void say(const char *fmt, const char *what) {
    printf("%u ", (unsigned)xTaskGetTickCount());
    printf(fmt, what);
    printf("\n");
}

static void until_tick(TickType_t tick) {
    TickType_t now = xTaskGetTickCount();
    if (tick > now) vTaskDelay(tick - now);
}

static void early(void *arg) {
    int *local = arg; /* app_main's stack: valid only because a higher-priority task runs first */
    printf("%u early sees %d\n", (unsigned)xTaskGetTickCount(), *local);
    *local = 99;
    vTaskDelete(NULL);
}

static void ranked(void *arg) {
    until_tick(10);
    say("ranked %s", pcTaskGetName(NULL));
    vTaskDelete(NULL);
}

static void equal(void *arg) {
    const char *name = arg;
    until_tick(10);
    say("equal %s 1", name);
    taskYIELD();
    say("equal %s 2", name);
    vTaskDelete(NULL);
}

static void ticker(void *arg) {
    (void)arg;
    until_tick(20);
    say("%s", "ticker");
    vTaskDelete(NULL);
}

static void reader(void *arg) {
    (void)arg;
    char c[2] = {0};
    uart_read_bytes(UART_NUM_2, c, 1, portMAX_DELAY);
    say("reader got %s", c);
    vTaskDelete(NULL);
}

static void uart_timeouts(void *arg) {
    (void)arg;
    until_tick(30);
    char buf[16] = {0};
    TickType_t t0 = xTaskGetTickCount();
    int n = uart_read_bytes(UART_NUM_2, buf, 10, 7);
    printf("%u read %d bytes in %u ticks\n", (unsigned)xTaskGetTickCount(), n, (unsigned)(xTaskGetTickCount() - t0));
    t0 = xTaskGetTickCount();
    n = uart_read_bytes(UART_NUM_2, buf, 10, 7); /* the rig sends "abc" at 392.5 ms */
    printf("%u read %d bytes '%s' in %u ticks\n", (unsigned)xTaskGetTickCount(), n, buf,
           (unsigned)(xTaskGetTickCount() - t0));
    vTaskDelete(NULL);
}

static int lab_socket(const char *ip, int port) {
    struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons(port)};
    a.sin_addr.s_addr = inet_addr(ip);
    int s = socket(AF_INET, SOCK_STREAM, 0);
    if (connect(s, (struct sockaddr *)&a, sizeof a) != 0) {
        printf("%u connect %s refused errno %d\n", (unsigned)xTaskGetTickCount(), ip, errno);
        close(s);
        return -1;
    }
    return s;
}

static void sockets(void *arg) {
    (void)arg;
    until_tick(50);
    lab_socket("192.168.50.7", 80);
    int s = lab_socket("192.168.50.200", 1883);
    say("%s", s >= 0 ? "connected" : "not connected");
    fd_set r;
    FD_ZERO(&r);
    FD_SET(s, &r);
    struct timeval tv = {.tv_sec = 0, .tv_usec = 250000};
    TickType_t t0 = xTaskGetTickCount();
    int ready = select(s + 1, &r, NULL, NULL, &tv);
    printf("%u select %d after %u ticks\n", (unsigned)xTaskGetTickCount(), ready, (unsigned)(xTaskGetTickCount() - t0));
    send(s, "ping", 4, 0);
    FD_ZERO(&r);
    FD_SET(s, &r);
    tv.tv_sec = 1;
    t0 = xTaskGetTickCount();
    ready = select(s + 1, &r, NULL, NULL, &tv);
    char buf[16] = {0};
    int n = recv(s, buf, sizeof buf - 1, 0);
    printf("%u select %d after %u ticks, recv %d '%s'\n", (unsigned)xTaskGetTickCount(), ready,
           (unsigned)(xTaskGetTickCount() - t0), n, buf);
    struct timeval rcv = {.tv_sec = 0, .tv_usec = 125000};
    setsockopt(s, SOL_SOCKET, SO_RCVTIMEO, &rcv, sizeof rcv);
    t0 = xTaskGetTickCount();
    n = recv(s, buf, sizeof buf, 0);
    printf("%u recv %d errno %s after %u ticks\n", (unsigned)xTaskGetTickCount(), n, errno == EAGAIN ? "EAGAIN" : "?",
           (unsigned)(xTaskGetTickCount() - t0));
    close(s);

    struct timeval now_tv;
    gettimeofday(&now_tv, NULL);
    struct timespec mono;
    clock_gettime(CLOCK_MONOTONIC, &mono);
    printf("%u clocks: esp_timer %lld us, gettimeofday %ld.%06ld, monotonic %ld.%09ld, time %ld\n",
           (unsigned)xTaskGetTickCount(), (long long)esp_timer_get_time(), (long)now_tv.tv_sec, (long)now_tv.tv_usec,
           (long)mono.tv_sec, mono.tv_nsec, (long)time(NULL));
    t0 = xTaskGetTickCount();
    usleep(25000);
    printf("%u usleep 25 ms = %u ticks\n", (unsigned)xTaskGetTickCount(), (unsigned)(xTaskGetTickCount() - t0));
    int64_t us0 = esp_timer_get_time();
    usleep(3000);
    printf("%u usleep 3 ms = %lld us\n", (unsigned)xTaskGetTickCount(), (long long)(esp_timer_get_time() - us0));

    int listener = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in any = {.sin_family = AF_INET, .sin_port = htons(5005), .sin_addr.s_addr = htonl(INADDR_ANY)};
    bind(listener, (struct sockaddr *)&any, sizeof any);
    listen(listener, 1);
    int client = accept(listener, NULL, NULL);
    n = recv(client, buf, 8, 0);
    printf("%u accepted, got %d bytes\n", (unsigned)xTaskGetTickCount(), n);
    n = recv(client, buf, 8, 0);
    printf("%u client left (%d)\n", (unsigned)xTaskGetTickCount(), n);
    close(client);
    close(listener);

    int u = socket(AF_INET, SOCK_DGRAM, 0);
    struct sockaddr_in monitor = {.sin_family = AF_INET, .sin_port = htons(8888)};
    monitor.sin_addr.s_addr = inet_addr("192.168.50.116");
    sendto(u, "hello", 5, 0, (struct sockaddr *)&monitor, sizeof monitor);
    close(u);
    say("%s", "done");
    vTaskDelete(NULL);
}

void app_main(void) {
    uart_config_t config = {.baud_rate = 115200, .data_bits = UART_DATA_8_BITS};
    uart_driver_install(UART_NUM_2, 256, 0, 0, NULL, 0);
    uart_param_config(UART_NUM_2, &config);
    int local = 7;
    xTaskCreate(early, "early", 2048, &local, 9, NULL);
    printf("%u after create local=%d\n", (unsigned)xTaskGetTickCount(), local);
    /* all become ready at tick 10: 7, 5, then the equals in the order they blocked, then 3 */
    xTaskCreate(ranked, "r3", 2048, NULL, 3, NULL);
    xTaskCreate(equal, "eqA", 2048, "A", 4, NULL);
    xTaskCreate(equal, "eqB", 2048, "B", 4, NULL);
    xTaskCreate(ranked, "r7", 2048, NULL, 7, NULL);
    xTaskCreate(ranked, "r5", 2048, NULL, 5, NULL);
    xTaskCreate(ticker, "ticker", 2048, NULL, 2, NULL);
    xTaskCreate(reader, "reader", 2048, NULL, 10, NULL);
    until_tick(25);
    xTaskCreate(uart_timeouts, "uart_timeouts", 2048, NULL, 6, NULL);
    xTaskCreate(sockets, "sockets", 4096, NULL, 6, NULL);
}
