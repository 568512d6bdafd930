/* Sends a datagram to the lab's telemetry address (192.168.50.200:5005) and logs the reply. */
#include <string.h>
#include "esp_log.h"
#include "lwip/sockets.h"

static const char *TAG = "udp_echo";

void app_main(void) {
    int sock = socket(AF_INET, SOCK_DGRAM, IPPROTO_IP);
    struct sockaddr_in lab = {.sin_family = AF_INET, .sin_port = htons(5005)};
    lab.sin_addr.s_addr = inet_addr("192.168.50.200");
    const char *hello = "telemetry 1";
    int sent = sendto(sock, hello, strlen(hello), 0, (struct sockaddr *)&lab, sizeof lab);
    ESP_LOGI(TAG, "sent %d bytes to 192.168.50.200:5005", sent);
    char reply[64];
    int n = recv(sock, reply, sizeof reply - 1, 0);
    if (n >= 0) {
        reply[n] = 0;
        ESP_LOGI(TAG, "reply: %s", reply);
    }
    close(sock);
}
