/* A small Robotat 3pi+ firmware as students write it, with a fragility planted on purpose for
 * `hil-runner search` to find: uart_rx assumes that each uart_read_bytes returns exactly one
 * whole odometry report and reads its keys without checking them (as the lab's field firmware
 * does). A read that begins mid-object, or a corrupted report, makes cJSON_Parse fail, and the
 * NULL it returns is dereferenced: the app crashes.
 *
 *   uart_tx  20  every 100 ms: CBOR [phiL, phiR] (float32 rpm) to the 32U4 on UART2
 *   uart_rx  19  odometry JSON from the 32U4 (the fragile read), then a pose request
 *   robotat  18  pose of agent 125 from 192.168.50.200:1883: the pose is the mocap's
 *   waypoints 17 waypoint server on TCP 5005: 8-byte (x, y) float pairs, followed in order
 * Controller: head for the current waypoint at 0.3 m/s, turn with a proportional gain. */
#include <math.h>
#include <stdio.h>
#include <string.h>
#include "cJSON.h"
#include "cbor.h"
#include "driver/uart.h"
#include "esp_event.h"
#include "esp_log.h"
#include "esp_netif.h"
#include "freertos/FreeRTOS.h"
#include "freertos/semphr.h"
#include "freertos/task.h"
#include "lwip/sockets.h"
#include "protocol_examples_common.h"

#define ROBOT_UART UART_NUM_2
#define AGENT 125
#define MARKER_OFFSET 3.2
#define SPEED 0.3
#define TURN_GAIN 3.0
#define REACHED 0.15
#define WHEEL_RADIUS 0.016
#define HALF_AXLE 0.0395
#define MAX_WAYPOINTS 512

static const char *TAG = "fragile";
static SemaphoreHandle_t lock;
static double x, y, theta; /* from the mocap */
static bool have_pose;
static float goals[MAX_WAYPOINTS][2];
static int goal_count, goal_next;
static float phi_left, phi_right;
static TaskHandle_t robotat_handle;
static double distance; /* odometry: metres driven */

static double wrap(double a) { return atan2(sin(a), cos(a)); }

static void steer(void) {
    while (goal_next < goal_count && hypot(goals[goal_next][0] - x, goals[goal_next][1] - y) < REACHED) goal_next++;
    if (!have_pose || goal_next >= goal_count) {
        phi_left = phi_right = 0;
        return;
    }
    double heading = atan2(goals[goal_next][1] - y, goals[goal_next][0] - x);
    double w = TURN_GAIN * wrap(heading - theta);
    double v = fabs(wrap(heading - theta)) > 1.0 ? 0.0 : SPEED;
    phi_left = (float)((v - HALF_AXLE * w) / WHEEL_RADIUS * 60.0 / (2 * M_PI));
    phi_right = (float)((v + HALF_AXLE * w) / WHEEL_RADIUS * 60.0 / (2 * M_PI));
}

static void uart_tx_task(void *arg) {
    (void)arg;
    uint8_t buf[16];
    TickType_t last = xTaskGetTickCount();
    for (;;) {
        xSemaphoreTake(lock, portMAX_DELAY);
        CborEncoder enc, array;
        cbor_encoder_init(&enc, buf, sizeof buf, 0);
        cbor_encoder_create_array(&enc, &array, 2);
        cbor_encode_float(&array, phi_left);
        cbor_encode_float(&array, phi_right);
        cbor_encoder_close_container(&enc, &array);
        xSemaphoreGive(lock);
        uart_write_bytes(ROBOT_UART, buf, cbor_encoder_get_buffer_size(&enc, buf));
        vTaskDelayUntil(&last, pdMS_TO_TICKS(100));
    }
}

static void uart_rx_task(void *arg) {
    (void)arg;
    char data[200];
    for (;;) {
        int len = uart_read_bytes(ROBOT_UART, data, sizeof data - 1, pdMS_TO_TICKS(100));
        if (len <= 0) continue;
        data[len] = '\0';
        /* THE PLANTED FRAGILITY: one read = one whole report, keys never checked */
        cJSON *report = cJSON_Parse(data);
        double drho = cJSON_GetObjectItem(report, "drho")->valuedouble;
        cJSON_Delete(report);
        /* the pose comes from the mocap; odometry paces the loop and counts the distance */
        xSemaphoreTake(lock, portMAX_DELAY);
        distance += drho;
        steer();
        xSemaphoreGive(lock);
        if (robotat_handle) xTaskNotifyGive(robotat_handle);
    }
}

static void robotat_task(void *arg) {
    int sock = *(int *)arg;
    char request[48], reply[256];
    int request_len = snprintf(request, sizeof request, "{\"dst\":1,\"cmd\":1,\"pld\":%d}", AGENT);
    for (;;) {
        ulTaskNotifyTake(pdTRUE, pdMS_TO_TICKS(100));
        send(sock, request, request_len, 0);
        struct timeval timeout = {.tv_sec = 1};
        setsockopt(sock, SOL_SOCKET, SO_RCVTIMEO, &timeout, sizeof timeout);
        int len = recv(sock, reply, sizeof reply - 1, 0);
        if (len <= 0) continue;
        reply[len] = '\0';
        cJSON *root = cJSON_Parse(reply);
        cJSON *data = cJSON_GetObjectItem(root, "data");
        if (cJSON_GetArraySize(data) >= 7) {
            double p[7];
            for (int i = 0; i < 7; i++) p[i] = cJSON_GetArrayItem(data, i)->valuedouble;
            bool zeros = p[0] == 0 && p[1] == 0 && p[3] == 0;
            if (!zeros) {
                double yaw = atan2(p[6] - p[4], p[3] - p[5]) + atan2(p[4] + p[6], p[5] + p[3]);
                xSemaphoreTake(lock, portMAX_DELAY);
                x = p[0];
                y = p[1];
                theta = wrap(yaw - MARKER_OFFSET);
                have_pose = true;
                xSemaphoreGive(lock);
            }
        }
        cJSON_Delete(root);
    }
}

static void waypoints_task(void *arg) {
    (void)arg;
    int listener = socket(AF_INET, SOCK_STREAM, 0);
    struct sockaddr_in addr = {.sin_family = AF_INET, .sin_port = htons(5005), .sin_addr.s_addr = htonl(INADDR_ANY)};
    bind(listener, (struct sockaddr *)&addr, sizeof addr);
    listen(listener, 1);
    for (;;) {
        int client = accept(listener, NULL, NULL);
        uint8_t buf[8];
        while (recv(client, buf, sizeof buf, 0) == (int)sizeof buf) {
            xSemaphoreTake(lock, portMAX_DELAY);
            if (goal_count < MAX_WAYPOINTS) memcpy(goals[goal_count++], buf, sizeof buf);
            xSemaphoreGive(lock);
        }
        close(client);
    }
}

void app_main(void) {
    lock = xSemaphoreCreateMutex();
    /* as Espressif's examples start: the netif and the default event loop before connecting */
    ESP_ERROR_CHECK(esp_netif_init());
    ESP_ERROR_CHECK(esp_event_loop_create_default());
    ESP_ERROR_CHECK(example_connect());
    struct sockaddr_in server = {.sin_family = AF_INET, .sin_port = htons(1883)};
    server.sin_addr.s_addr = inet_addr("192.168.50.200");
    int sock = socket(AF_INET, SOCK_STREAM, 0);
    if (connect(sock, (struct sockaddr *)&server, sizeof server) != 0) {
        ESP_LOGE(TAG, "no Robotat server");
        return;
    }
    uart_config_t config = {.baud_rate = 115200, .data_bits = UART_DATA_8_BITS, .stop_bits = UART_STOP_BITS_1};
    ESP_ERROR_CHECK(uart_driver_install(ROBOT_UART, 1024, 0, 0, NULL, 0));
    ESP_ERROR_CHECK(uart_param_config(ROBOT_UART, &config));
    xTaskCreate(uart_tx_task, "uart_tx", 4096, NULL, 20, NULL);
    xTaskCreate(uart_rx_task, "uart_rx", 8192, NULL, 19, NULL);
    xTaskCreate(robotat_task, "robotat", 8192, &sock, 18, &robotat_handle);
    xTaskCreate(waypoints_task, "waypoints", 4096, NULL, 17, NULL);
    ESP_LOGI(TAG, "running");
    for (;;) {
        vTaskDelay(pdMS_TO_TICKS(5000));
        xSemaphoreTake(lock, portMAX_DELAY);
        double driven = distance;
        xSemaphoreGive(lock);
        ESP_LOGI(TAG, "odometry: %.2f m driven", driven);
    }
}
