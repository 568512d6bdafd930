/* The UART VFS and select(), for the rig (virtual clock) or a pty and a loopback server (real
 * clock): /dev/uart/2 through the driver (esp_vfs_dev.h's 5.2 names, driver/uart_vfs.h's 5.3
 * ones), select() alone on it (a timeout of ceil(ms / tick) + 1 ticks; readable when a chunk
 * comes, or at once while bytes are buffered), reads that stop at a newline with CR turned into
 * LF, O_NONBLOCK, writes with LF sent as CRLF, select() over the UART and a socket to
 * 192.168.50.200:1883 (lwIP's timeout; either one readable), poll() on the UART, a UART without
 * its driver (EINTR), a UART without a TX buffer asked for writing. A step starts every 50 ticks;
 * where the peer must send, the app prompts "step N" on UART 2 first. */
#include <errno.h>
#include <fcntl.h>
#include <poll.h>
#include <stdio.h>
#include <string.h>
#include <sys/select.h>
#include <unistd.h>
#include "driver/uart.h"
#include "driver/uart_vfs.h"
#include "esp_err.h"
#include "esp_vfs_dev.h"
#include "freertos/FreeRTOS.h"
#include "freertos/task.h"
#include "lwip/sockets.h"

#define PORT UART_NUM_2

static int uart_fd;
static TickType_t t0;

static void start(void) { t0 = xTaskGetTickCount(); }
static unsigned ticks(void) { return (unsigned)(xTaskGetTickCount() - t0); }

static void prompt(int n) {
    char line[16];
    int len = snprintf(line, sizeof line, "step %d\n", n);
    uart_write_bytes(PORT, line, (size_t)len);
}

/* select() for reading on the UART and, when sock >= 0, the socket. */
static int wait_readable(int sock, int ms, bool *uart, bool *socket_ready) {
    fd_set r;
    FD_ZERO(&r);
    FD_SET(uart_fd, &r);
    if (sock >= 0) FD_SET(sock, &r);
    struct timeval tv = {.tv_sec = ms / 1000, .tv_usec = (ms % 1000) * 1000};
    int n = select((sock > uart_fd ? sock : uart_fd) + 1, &r, NULL, NULL, &tv);
    *uart = FD_ISSET(uart_fd, &r);
    *socket_ready = sock >= 0 && FD_ISSET(sock, &r);
    return n;
}

/* What a read gave, newlines written as \n. */
static void show_read(const char *what, const char *buf, int n) {
    char shown[64];
    int k = 0;
    for (int i = 0; i < n && k < (int)sizeof shown - 3; i++) {
        if (buf[i] == '\n') shown[k++] = '\\', shown[k++] = 'n';
        else if (buf[i] == '\r') shown[k++] = '\\', shown[k++] = 'r';
        else shown[k++] = buf[i];
    }
    shown[k] = '\0';
    printf("%s %d '%s'\n", what, n, shown);
}

void app_main(void) {
    const uart_config_t cfg = {.baud_rate = 115200, .data_bits = UART_DATA_8_BITS, .stop_bits = UART_STOP_BITS_1};
    ESP_ERROR_CHECK(uart_driver_install(PORT, 1024, 0, 0, NULL, 0));
    ESP_ERROR_CHECK(uart_param_config(PORT, &cfg));
    uart_fd = open("/dev/uart/2", O_RDWR);
    printf("open /dev/uart/2: %s\n", uart_fd >= 0 ? "ok" : strerror(errno));
    int bad = open("/dev/uart/7", O_RDWR);
    printf("open /dev/uart/7: %d %s\n", bad, errno == ENOENT ? "ENOENT" : "?");
    uart_vfs_dev_register();       /* 5.3's name; there from start-up anyway */
    esp_vfs_dev_uart_use_driver(PORT); /* 5.2's name of uart_vfs_dev_use_driver */
    TickType_t wake = xTaskGetTickCount();
    bool uart, sock_ready;
    char buf[32];

    /* nothing comes: 300 ms = 30 ticks, + 1 */
    vTaskDelayUntil(&wake, 50);
    start();
    int n = wait_readable(-1, 300, &uart, &sock_ready);
    printf("quiet uart: select %d after %u ticks\n", n, ticks());

    /* "hi\r": readable when the chunk comes; one character read, the rest keeps it readable */
    vTaskDelayUntil(&wake, 50);
    prompt(1);
    start();
    n = wait_readable(-1, 2000, &uart, &sock_ready);
    printf("uart: select %d readable %d after %u ticks\n", n, uart, ticks());
    show_read("read", buf, (int)read(uart_fd, buf, 1));
    start();
    n = wait_readable(-1, 0, &uart, &sock_ready);
    printf("still buffered: select %d readable %d after %u ticks\n", n, uart, ticks());
    show_read("read", buf, (int)read(uart_fd, buf, sizeof buf));

    fcntl(uart_fd, F_SETFL, O_NONBLOCK);
    int nb = read(uart_fd, buf, sizeof buf);
    printf("non-blocking read %d %s, flags nonblock %d\n", nb, errno == EWOULDBLOCK ? "EWOULDBLOCK" : "?",
           (fcntl(uart_fd, F_GETFL) & O_NONBLOCK) != 0);
    fcntl(uart_fd, F_SETFL, 0);
    printf("write %d\n", (int)write(uart_fd, "ok\n", 3));

    /* a socket and the UART in one select */
    vTaskDelayUntil(&wake, 50);
    int sock = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in robotat = {.sin_family = AF_INET, .sin_port = htons(1883)};
    robotat.sin_addr.s_addr = inet_addr("192.168.50.200");
    printf("connect %d\n", connect(sock, (struct sockaddr *)&robotat, sizeof robotat));
    start();
    n = wait_readable(sock, 250, &uart, &sock_ready);
    printf("quiet both: select %d after %u ticks\n", n, ticks());

    vTaskDelayUntil(&wake, 50);
    prompt(2);
    start();
    n = wait_readable(sock, 2000, &uart, &sock_ready);
    printf("both: select %d uart %d socket %d after %u ticks\n", n, uart, sock_ready, ticks());
    show_read("read", buf, (int)read(uart_fd, buf, sizeof buf));
    send(sock, "ping", 4, 0);
    n = wait_readable(sock, 2000, &uart, &sock_ready);
    printf("both: select %d uart %d socket %d\n", n, uart, sock_ready);
    show_read("recv", buf, (int)recv(sock, buf, sizeof buf, 0));

    /* poll() on the UART: ESP-IDF's poll is select underneath (100 ms = 10 ticks, + 1) */
    vTaskDelayUntil(&wake, 50);
    struct pollfd p = {.fd = uart_fd, .events = POLLIN};
    start();
    n = poll(&p, 1, 100);
    printf("quiet poll %d after %u ticks\n", n, ticks());
    vTaskDelayUntil(&wake, 50);
    prompt(3);
    start();
    n = poll(&p, 1, 2000);
    printf("poll %d revents POLLIN %d after %u ticks\n", n, (p.revents & POLLIN) != 0, ticks());
    show_read("read", buf, (int)read(uart_fd, buf, sizeof buf));

    /* UART 1 has no driver: select fails as esp_vfs_select does */
    int other = open("/dev/uart/1", O_RDWR);
    fd_set r;
    FD_ZERO(&r);
    FD_SET(other, &r);
    struct timeval tv = {.tv_sec = 0, .tv_usec = 50000};
    n = select(other + 1, &r, NULL, NULL, &tv);
    printf("no driver: select %d %s\n", n, errno == EINTR ? "EINTR" : "?");
    close(other);

    /* writable only when a TX ring buffer item has gone: without one, never (50 ms = 5 ticks, + 1) */
    fd_set w;
    FD_ZERO(&w);
    FD_SET(uart_fd, &w);
    start();
    n = select(uart_fd + 1, NULL, &w, NULL, &tv);
    printf("writable: select %d after %u ticks\n", n, ticks());
    printf("close %d\n", close(uart_fd));
    close(sock);
    printf("done\n");
    fflush(stdout);
    vTaskDelay(portMAX_DELAY);
}
