/* WiFi, netif and the default event loop. There is no radio: esp_wifi_start posts STA_START and
 * esp_wifi_connect posts STA_CONNECTED then IP_EVENT_STA_GOT_IP (with the interface address), all
 * delivered in order by the event-loop task so apps waiting on event-group bits proceed. A
 * soft-AP starts (AP_START, with the chip's "wifi:mode : softAP (MAC)" line and esp_netif's DHCP
 * server line) and stops (AP_STOP); no station ever joins it. */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <net/if.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "hil_drivers.h"
#include "esp_event.h"
#include "esp_log.h"
#include "esp_mac.h"
#include "esp_netif.h"
#include "esp_wifi.h"
#include "freertos/queue.h"

ESP_EVENT_DEFINE_BASE(WIFI_EVENT);
ESP_EVENT_DEFINE_BASE(IP_EVENT);

/* ---- event loop ---- */

#define MAX_HANDLERS 32
#define MAX_EVENT_DATA 128
#define EVENT_TASK_PRIORITY 20

struct handler {
    esp_event_base_t base;
    int32_t id;
    esp_event_handler_t fn;
    void *arg;
    bool in_use;
};

struct event {
    esp_event_base_t base;
    int32_t id;
    size_t size;
    uint8_t data[MAX_EVENT_DATA];
};

static struct handler handlers[MAX_HANDLERS];
static QueueHandle_t event_queue;
static void dispatch_event(struct event *ev);
static void ap_netif_start(void);

static void event_task(void *arg) {
    (void)arg;
    struct event ev;
    for (;;) {
        if (xQueueReceive(event_queue, &ev, portMAX_DELAY) != pdTRUE) continue;
        dispatch_event(&ev);
    }
}

static void dispatch_event(struct event *ev) {
    if (ev->base == IP_EVENT && ev->id == IP_EVENT_STA_GOT_IP) {
        /* the address as it is now: apps may set a static IP in their STA_CONNECTED handler */
        ip_event_got_ip_t *got_ip = (ip_event_got_ip_t *)ev->data;
        esp_netif_get_ip_info(got_ip->esp_netif, &got_ip->ip_info);
    }
    /* ESP-IDF's default handler (registered by esp_netif_create_default_wifi_ap, so before the
     * app's) starts the AP's interface and its DHCP server */
    if (ev->base == WIFI_EVENT && ev->id == WIFI_EVENT_AP_START) ap_netif_start();
    for (int i = 0; i < MAX_HANDLERS; i++) {
        struct handler *h = &handlers[i];
        if (!h->in_use) continue;
        if (h->base != ESP_EVENT_ANY_BASE && h->base != ev->base) continue;
        if (h->id != ESP_EVENT_ANY_ID && h->id != ev->id) continue;
        h->fn(h->arg, ev->base, ev->id, ev->size ? ev->data : NULL);
    }
}

esp_err_t esp_event_loop_create_default(void) {
    if (event_queue) return ESP_ERR_INVALID_STATE;
    event_queue = xQueueCreate(32, sizeof(struct event));
    if (!event_queue) return ESP_ERR_NO_MEM;
    if (xTaskCreate(event_task, "sys_evt", 2304, NULL, EVENT_TASK_PRIORITY, NULL) != pdPASS) return ESP_ERR_NO_MEM;
    return ESP_OK;
}

esp_err_t esp_event_loop_delete_default(void) { return ESP_OK; }

esp_err_t esp_event_handler_instance_register(esp_event_base_t base, int32_t id, esp_event_handler_t fn, void *arg,
                                              esp_event_handler_instance_t *instance) {
    if (!fn) return ESP_ERR_INVALID_ARG;
    for (int i = 0; i < MAX_HANDLERS; i++) {
        if (handlers[i].in_use) continue;
        handlers[i] = (struct handler){.base = base, .id = id, .fn = fn, .arg = arg, .in_use = true};
        if (instance) *instance = &handlers[i];
        return ESP_OK;
    }
    return ESP_ERR_NO_MEM;
}

esp_err_t esp_event_handler_register(esp_event_base_t base, int32_t id, esp_event_handler_t fn, void *arg) {
    return esp_event_handler_instance_register(base, id, fn, arg, NULL);
}

esp_err_t esp_event_handler_instance_unregister(esp_event_base_t base, int32_t id,
                                                esp_event_handler_instance_t instance) {
    (void)base;
    (void)id;
    struct handler *h = instance;
    if (!h) return ESP_ERR_INVALID_ARG;
    h->in_use = false;
    return ESP_OK;
}

esp_err_t esp_event_handler_unregister(esp_event_base_t base, int32_t id, esp_event_handler_t fn) {
    for (int i = 0; i < MAX_HANDLERS; i++)
        if (handlers[i].in_use && handlers[i].base == base && handlers[i].id == id && handlers[i].fn == fn)
            handlers[i].in_use = false;
    return ESP_OK;
}

esp_err_t esp_event_post(esp_event_base_t base, int32_t id, const void *data, size_t size, TickType_t ticks) {
    if (!event_queue) {
        hil_log('E', "event", "event posted before esp_event_loop_create_default()");
        return ESP_ERR_INVALID_STATE;
    }
    if (size > MAX_EVENT_DATA) return ESP_ERR_INVALID_ARG;
    struct event e = {.base = base, .id = id, .size = size};
    if (size) memcpy(e.data, data, size);
    return xQueueSend(event_queue, &e, ticks) == pdTRUE ? ESP_OK : ESP_ERR_TIMEOUT;
}

/* ---- netif ---- */

struct esp_netif_obj {
    const char *if_key;
    esp_netif_ip_info_t ip_info;
    bool dhcpc_running;
};

static struct esp_netif_obj sta_netif = {.if_key = "WIFI_STA_DEF", .dhcpc_running = true};
static struct esp_netif_obj ap_netif = {.if_key = "WIFI_AP_DEF"};
static bool sta_created, ap_created;

esp_err_t esp_netif_init(void) { return ESP_OK; }
esp_err_t esp_netif_deinit(void) { return ESP_OK; }

esp_netif_t *esp_netif_create_default_wifi_sta(void) {
    sta_created = true;
    /* The address a DHCP server of the lab would hand out; a static IP set by the app replaces it. */
    sta_netif.ip_info.ip.addr = ESP_IP4TOADDR(192, 168, 50, 100);
    sta_netif.ip_info.netmask.addr = ESP_IP4TOADDR(255, 255, 255, 0);
    sta_netif.ip_info.gw.addr = ESP_IP4TOADDR(192, 168, 50, 1);
    return &sta_netif;
}

/* esp_netif_lwip.c's esp_netif_start_api for the AP: its DHCP server starts, with this line. */
static void ap_netif_start(void) {
    if (!ap_created) return;
    esp_netif_ip_info_t *ip = &ap_netif.ip_info;
    ESP_LOGI("esp_netif_lwip", "DHCP server started on interface %s with IP: " IPSTR, ap_netif.if_key, IP2STR(&ip->ip));
}

esp_netif_t *esp_netif_create_default_wifi_ap(void) {
    ap_created = true;
    ap_netif.ip_info.ip.addr = ESP_IP4TOADDR(192, 168, 4, 1);
    ap_netif.ip_info.netmask.addr = ESP_IP4TOADDR(255, 255, 255, 0);
    ap_netif.ip_info.gw.addr = ESP_IP4TOADDR(192, 168, 4, 1);
    return &ap_netif;
}

void esp_netif_destroy(esp_netif_t *netif) { (void)netif; }
void esp_netif_destroy_default_wifi(void *netif) { (void)netif; }

esp_netif_t *esp_netif_get_handle_from_ifkey(const char *if_key) {
    if (sta_created && strcmp(if_key, sta_netif.if_key) == 0) return &sta_netif;
    if (ap_created && strcmp(if_key, ap_netif.if_key) == 0) return &ap_netif;
    return NULL;
}

esp_err_t esp_netif_dhcpc_stop(esp_netif_t *netif) {
    if (!netif) return ESP_ERR_ESP_NETIF_INVALID_PARAMS;
    if (!netif->dhcpc_running) return ESP_ERR_ESP_NETIF_DHCP_ALREADY_STOPPED;
    netif->dhcpc_running = false;
    return ESP_OK;
}

esp_err_t esp_netif_dhcpc_start(esp_netif_t *netif) {
    if (!netif) return ESP_ERR_ESP_NETIF_INVALID_PARAMS;
    if (netif->dhcpc_running) return ESP_ERR_ESP_NETIF_DHCP_ALREADY_STARTED;
    netif->dhcpc_running = true;
    return ESP_OK;
}

esp_err_t esp_netif_set_ip_info(esp_netif_t *netif, const esp_netif_ip_info_t *ip_info) {
    if (!netif || !ip_info) return ESP_ERR_ESP_NETIF_INVALID_PARAMS;
    netif->ip_info = *ip_info;
    return ESP_OK;
}

esp_err_t esp_netif_get_ip_info(esp_netif_t *netif, esp_netif_ip_info_t *ip_info) {
    if (!netif || !ip_info) return ESP_ERR_ESP_NETIF_INVALID_PARAMS;
    *ip_info = netif->ip_info;
    return ESP_OK;
}

esp_err_t esp_netif_set_dns_info(esp_netif_t *netif, esp_netif_dns_type_t type, esp_netif_dns_info_t *dns) {
    (void)type;
    return netif && dns ? ESP_OK : ESP_ERR_ESP_NETIF_INVALID_PARAMS;
}

esp_err_t esp_netif_set_hostname(esp_netif_t *netif, const char *hostname) {
    return netif && hostname ? ESP_OK : ESP_ERR_ESP_NETIF_INVALID_PARAMS;
}

void esp_netif_set_ip4_addr(esp_ip4_addr_t *addr, uint8_t a, uint8_t b, uint8_t c, uint8_t d) {
    addr->addr = ESP_IP4TOADDR(a, b, c, d);
}

char *esp_ip4addr_ntoa(const esp_ip4_addr_t *addr, char *buf, int buflen) {
    struct in_addr in = {.s_addr = addr->addr};
    return inet_ntop(AF_INET, &in, buf, (socklen_t)buflen) ? buf : NULL;
}

uint32_t esp_ip4addr_aton(const char *addr) { return ipaddr_addr(addr); }

esp_err_t esp_netif_str_to_ip4(const char *src, esp_ip4_addr_t *dst) {
    struct in_addr in;
    if (!src || !dst || inet_pton(AF_INET, src, &in) != 1) return ESP_FAIL;
    dst->addr = in.s_addr;
    return ESP_OK;
}

uint32_t ipaddr_addr(const char *cp) {
    struct in_addr in;
    return inet_pton(AF_INET, cp, &in) == 1 ? in.s_addr : 0xffffffffu;
}

/* ---- WiFi ---- */

static bool wifi_inited, wifi_started, wifi_connected;
static wifi_mode_t wifi_mode = WIFI_MODE_NULL;
static wifi_config_t sta_config, ap_config;

esp_err_t esp_wifi_init(const wifi_init_config_t *config) {
    if (!config || config->magic != WIFI_INIT_CONFIG_MAGIC) return ESP_ERR_INVALID_ARG;
    wifi_inited = true;
    return ESP_OK;
}

esp_err_t esp_wifi_deinit(void) {
    if (wifi_started) return ESP_ERR_WIFI_NOT_STOPPED;
    wifi_inited = false;
    return ESP_OK;
}

esp_err_t esp_wifi_set_mode(wifi_mode_t mode) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (mode >= WIFI_MODE_MAX) return ESP_ERR_INVALID_ARG;
    wifi_mode = mode;
    return ESP_OK;
}

esp_err_t esp_wifi_get_mode(wifi_mode_t *mode) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!mode) return ESP_ERR_INVALID_ARG;
    *mode = wifi_mode;
    return ESP_OK;
}

/* What the chip refuses of a soft-AP's configuration: a channel past 13 (0 picks one; the default
 * country is CN, 1–13) and, but for an open AP, a password shorter than 8 characters. */
static esp_err_t check_ap_config(const wifi_ap_config_t *ap) {
    if (ap->channel > 13) return ESP_ERR_INVALID_ARG;
    if (ap->authmode != WIFI_AUTH_OPEN && strnlen((const char *)ap->password, sizeof ap->password) < 8)
        return ESP_ERR_WIFI_PASSWORD;
    return ESP_OK;
}

esp_err_t esp_wifi_set_config(wifi_interface_t interface, wifi_config_t *conf) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!conf) return ESP_ERR_INVALID_ARG;
    if (interface == WIFI_IF_STA) {
        sta_config = *conf;
    } else if (interface == WIFI_IF_AP) {
        esp_err_t err = check_ap_config(&conf->ap);
        if (err != ESP_OK) return err;
        ap_config = *conf;
    } else {
        return ESP_ERR_WIFI_IF;
    }
    return ESP_OK;
}

esp_err_t esp_wifi_get_config(wifi_interface_t interface, wifi_config_t *conf) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!conf) return ESP_ERR_INVALID_ARG;
    if (interface == WIFI_IF_STA) *conf = sta_config;
    else if (interface == WIFI_IF_AP) *conf = ap_config;
    else return ESP_ERR_WIFI_IF;
    return ESP_OK;
}

esp_err_t esp_wifi_set_storage(wifi_storage_t storage) {
    (void)storage;
    return wifi_inited ? ESP_OK : ESP_ERR_WIFI_NOT_INIT;
}

/* The station's power save: ESP-IDF's default is WIFI_PS_MIN_MODEM. The rig is told (on the virtual
 * clock HIL_MSG_WIFI_PS, on the real clock a datagram to HIL_WIFI_PS_ADDR), and its Wi-Fi link
 * model follows the app's choice from then on. */
static wifi_ps_type_t ps_mode = WIFI_PS_MIN_MODEM;

esp_err_t esp_wifi_set_ps(wifi_ps_type_t type) {
    if (type != WIFI_PS_NONE && type != WIFI_PS_MIN_MODEM && type != WIFI_PS_MAX_MODEM)
        return ESP_ERR_INVALID_ARG;
    ps_mode = type;
    if (hil_virtual) {
        uint8_t mode = (uint8_t)type;
        hil_lock();
        hil_link_send_locked(HIL_MSG_WIFI_PS, &mode, 1, NULL, 0);
        hil_unlock();
    } else {
        hil_net_tell_rig("HIL_WIFI_PS_ADDR", (uint8_t)type);
    }
    return ESP_OK;
}

esp_err_t esp_wifi_get_ps(wifi_ps_type_t *type) {
    if (!type) return ESP_ERR_INVALID_ARG;
    *type = ps_mode;
    return ESP_OK;
}

static bool sta_mode(void) { return wifi_mode == WIFI_MODE_STA || wifi_mode == WIFI_MODE_APSTA; }
static bool ap_mode(void) { return wifi_mode == WIFI_MODE_AP || wifi_mode == WIFI_MODE_APSTA; }

/* The Wi-Fi library's line at a start with a soft-AP: "wifi:mode : softAP (MAC)", or "wifi:mode :
 * sta (MAC) + softAP (MAC)" with a station too (the library's own format: no space after the
 * tag). A station alone logs nothing here, as before. */
static void log_ap_mode(void) {
    uint8_t sta_mac[6], ap_mac[6];
    esp_read_mac(sta_mac, ESP_MAC_WIFI_STA);
    esp_read_mac(ap_mac, ESP_MAC_WIFI_SOFTAP);
    unsigned ms = (unsigned)esp_log_timestamp();
    if (wifi_mode == WIFI_MODE_APSTA)
        esp_log_write(ESP_LOG_INFO, "wifi", "I (%u) wifi:mode : sta (" MACSTR ") + softAP (" MACSTR ")\n", ms,
                      MAC2STR(sta_mac), MAC2STR(ap_mac));
    else
        esp_log_write(ESP_LOG_INFO, "wifi", "I (%u) wifi:mode : softAP (" MACSTR ")\n", ms, MAC2STR(ap_mac));
}

esp_err_t esp_wifi_start(void) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (wifi_started) return ESP_OK;
    wifi_started = true;
    if (ap_mode()) log_ap_mode();
    if (sta_mode()) esp_event_post(WIFI_EVENT, WIFI_EVENT_STA_START, NULL, 0, portMAX_DELAY);
    if (ap_mode()) esp_event_post(WIFI_EVENT, WIFI_EVENT_AP_START, NULL, 0, portMAX_DELAY);
    return ESP_OK;
}

esp_err_t esp_wifi_stop(void) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!wifi_started) return ESP_OK;
    if (wifi_connected) esp_wifi_disconnect();
    wifi_started = false;
    if (sta_mode()) esp_event_post(WIFI_EVENT, WIFI_EVENT_STA_STOP, NULL, 0, portMAX_DELAY);
    if (ap_mode()) esp_event_post(WIFI_EVENT, WIFI_EVENT_AP_STOP, NULL, 0, portMAX_DELAY);
    return ESP_OK;
}

/* No station ever joins the host's soft-AP. */
esp_err_t esp_wifi_ap_get_sta_list(wifi_sta_list_t *sta) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!sta) return ESP_ERR_INVALID_ARG;
    if (!ap_mode()) return ESP_ERR_WIFI_MODE;
    memset(sta, 0, sizeof *sta);
    return ESP_OK;
}

esp_err_t esp_wifi_ap_get_sta_aid(const uint8_t mac[6], uint16_t *aid) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!mac || !aid) return ESP_ERR_INVALID_ARG;
    if (!ap_mode()) return ESP_ERR_WIFI_MODE;
    return ESP_ERR_NOT_FOUND;
}

esp_err_t esp_wifi_deauth_sta(uint16_t aid) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!ap_mode()) return ESP_ERR_WIFI_MODE;
    return aid == 0 ? ESP_OK : ESP_ERR_NOT_FOUND;
}

esp_err_t esp_wifi_connect(void) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!wifi_started) return ESP_ERR_WIFI_NOT_STARTED;
    if (!sta_mode()) return ESP_ERR_WIFI_MODE;
    if (wifi_connected) return ESP_OK;
    wifi_connected = true;
    wifi_event_sta_connected_t connected = {.channel = 6, .authmode = sta_config.sta.threshold.authmode, .aid = 1};
    size_t ssid_len = strnlen((const char *)sta_config.sta.ssid, sizeof connected.ssid);
    memcpy(connected.ssid, sta_config.sta.ssid, ssid_len);
    connected.ssid_len = (uint8_t)ssid_len;
    esp_event_post(WIFI_EVENT, WIFI_EVENT_STA_CONNECTED, &connected, sizeof connected, portMAX_DELAY);
    ip_event_got_ip_t got_ip = {.esp_netif = &sta_netif, .ip_info = sta_netif.ip_info, .ip_changed = true};
    esp_event_post(IP_EVENT, IP_EVENT_STA_GOT_IP, &got_ip, sizeof got_ip, portMAX_DELAY);
    return ESP_OK;
}

esp_err_t esp_wifi_disconnect(void) {
    if (!wifi_inited) return ESP_ERR_WIFI_NOT_INIT;
    if (!wifi_started) return ESP_ERR_WIFI_NOT_STARTED;
    if (!wifi_connected) return ESP_OK;
    wifi_connected = false;
    wifi_event_sta_disconnected_t disconnected = {.reason = WIFI_REASON_ASSOC_LEAVE, .rssi = -40};
    size_t ssid_len = strnlen((const char *)sta_config.sta.ssid, sizeof disconnected.ssid);
    memcpy(disconnected.ssid, sta_config.sta.ssid, ssid_len);
    disconnected.ssid_len = (uint8_t)ssid_len;
    esp_event_post(WIFI_EVENT, WIFI_EVENT_STA_DISCONNECTED, &disconnected, sizeof disconnected, portMAX_DELAY);
    return ESP_OK;
}

esp_err_t esp_wifi_sta_get_ap_info(wifi_ap_record_t *ap_info) {
    if (!wifi_connected) return ESP_ERR_WIFI_CONN;
    memset(ap_info, 0, sizeof *ap_info);
    ap_info->primary = 6;
    ap_info->rssi = -40;
    memcpy(ap_info->ssid, sta_config.sta.ssid, sizeof sta_config.sta.ssid);
    ap_info->authmode = sta_config.sta.threshold.authmode;
    return ESP_OK;
}

/* ---- descriptions and IPv6 (none on the rig's Wi-Fi) ---- */

const char *esp_netif_get_desc(esp_netif_t *netif) {
    if (netif == &sta_netif) return "sta";
    if (netif == &ap_netif) return "ap";
    return NULL;
}

/* Sockets bound to the interface go out on loopback: its index. */
int esp_netif_get_netif_impl_index(esp_netif_t *netif) {
    (void)netif;
    return (int)if_nametoindex("lo");
}

esp_err_t esp_netif_create_ip6_linklocal(esp_netif_t *netif) {
    return netif ? ESP_OK : ESP_ERR_ESP_NETIF_INVALID_PARAMS;
}

esp_err_t esp_netif_get_ip6_linklocal(esp_netif_t *netif, esp_ip6_addr_t *if_ip6) {
    (void)netif;
    (void)if_ip6;
    return ESP_FAIL;
}

esp_err_t esp_netif_get_ip6_global(esp_netif_t *netif, esp_ip6_addr_t *if_ip6) {
    (void)netif;
    (void)if_ip6;
    return ESP_FAIL;
}

int esp_netif_get_all_ip6(esp_netif_t *netif, esp_ip6_addr_t if_ip6[]) {
    (void)netif;
    (void)if_ip6;
    return 0;
}

esp_ip6_addr_type_t esp_netif_ip6_get_addr_type(esp_ip6_addr_t *ip6_addr) {
    if (!ip6_addr) return ESP_IP6_ADDR_IS_UNKNOWN;
    uint32_t first = ntohl(ip6_addr->addr[0]);
    if ((first & 0xffc00000u) == 0xfe800000u) return ESP_IP6_ADDR_IS_LINK_LOCAL;
    if ((first & 0xffc00000u) == 0xfec00000u) return ESP_IP6_ADDR_IS_SITE_LOCAL;
    if ((first & 0xfe000000u) == 0xfc000000u) return ESP_IP6_ADDR_IS_UNIQUE_LOCAL;
    if (ip6_addr->addr[0] == 0 && ip6_addr->addr[1] == 0 && ntohl(ip6_addr->addr[2]) == 0xffffu)
        return ESP_IP6_ADDR_IS_IPV4_MAPPED_IPV6;
    if ((first & 0xe0000000u) == 0x20000000u) return ESP_IP6_ADDR_IS_GLOBAL;
    return ESP_IP6_ADDR_IS_UNKNOWN;
}

/* The interfaces made so far: station, then soft-AP. */
esp_netif_t *esp_netif_next_unsafe(esp_netif_t *esp_netif) {
    if (esp_netif == NULL) return sta_created ? &sta_netif : ap_created ? &ap_netif : NULL;
    if (esp_netif == &sta_netif) return ap_created ? &ap_netif : NULL;
    return NULL;
}
