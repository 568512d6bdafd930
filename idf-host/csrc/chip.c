/* Chip, flash and MAC identity of the host build: an ESP32-D0WD with CONFIG_HIL_FLASH_CHIP_SIZE_MB
 * of flash and the base MAC CONFIG_HIL_BASE_MAC. */
#include <stdbool.h>
#include <stdio.h>
#include <string.h>
#include "esp_chip_info.h"
#include "esp_flash.h"
#include "esp_idf_version.h"
#include "esp_log.h"
#include "esp_mac.h"
#include "spi_flash_mmap.h"

void esp_chip_info(esp_chip_info_t *out_info) {
    memset(out_info, 0, sizeof *out_info);
    out_info->model = CHIP_ESP32;
    out_info->features = CHIP_FEATURE_WIFI_BGN | CHIP_FEATURE_BT | CHIP_FEATURE_BLE;
    out_info->revision = (uint16_t)CONFIG_HIL_CHIP_REVISION;
    out_info->cores = 2;
}

const char *esp_get_idf_version(void) { return "v" CONFIG_HIL_IDF_VERSION "-hil"; }

/* ---- flash ---- */

esp_flash_t *esp_flash_default_chip = NULL;

static uint32_t header_size(void) {
    const char *s = CONFIG_ESPTOOLPY_FLASHSIZE; /* "4MB" */
    unsigned mb = 0;
    if (sscanf(s, "%uMB", &mb) != 1) mb = 2;
    return mb * 1024u * 1024u;
}

static uint32_t physical_size(void) { return (uint32_t)CONFIG_HIL_FLASH_CHIP_SIZE_MB * 1024u * 1024u; }

esp_err_t esp_flash_get_physical_size(esp_flash_t *chip, uint32_t *flash_size) {
    (void)chip;
    if (!flash_size) return ESP_ERR_INVALID_ARG;
    *flash_size = physical_size();
    return ESP_OK;
}

/* ESP-IDF's esp_flash_init_default_chip keeps the header's size when the chip is larger ("Detected
 * size(4096k) larger than the size in the binary image header(2048k). Using the size in the
 * binary image header.") and refuses to boot when it is smaller. */
esp_err_t esp_flash_get_size(esp_flash_t *chip, uint32_t *out_size) {
    (void)chip;
    if (!out_size) return ESP_ERR_INVALID_ARG;
    uint32_t header = header_size(), physical = physical_size();
    *out_size = header < physical ? header : physical;
    return ESP_OK;
}

/* A generic 4 MB chip's JEDEC ID: manufacturer, type, capacity (log2 of the size). */
esp_err_t esp_flash_read_id(esp_flash_t *chip, uint32_t *out_id) {
    (void)chip;
    if (!out_id) return ESP_ERR_INVALID_ARG;
    uint32_t capacity = 0;
    for (uint32_t s = physical_size(); s > 1; s >>= 1) capacity++;
    *out_id = (0x20u << 16) | (0x40u << 8) | capacity;
    return ESP_OK;
}

uint32_t spi_flash_get_chip_size(void) {
    uint32_t size = 0;
    esp_flash_get_size(NULL, &size);
    return size;
}

/* ---- MAC ----
 * ESP-IDF 5.x's mac_addr.c: a table of the ESP32's interfaces (station, soft-AP, Bluetooth,
 * Ethernet) and the base, factory and custom eFuse MACs. esp_iface_mac_addr_set fills an entry;
 * esp_read_mac returns a set entry, else derives it from the base (factory unless set: station =
 * base, soft-AP +1, Bluetooth +2, Ethernet +3) and keeps it, so a later base does not change it. */

static const char *MAC_TAG = "system_api";

struct mac_entry {
    esp_mac_type_t type;
    bool set;
    uint8_t mac[6];
};

static struct mac_entry mac_table[] = {
    {ESP_MAC_WIFI_STA, false, {0}}, {ESP_MAC_WIFI_SOFTAP, false, {0}},   {ESP_MAC_BT, false, {0}},
    {ESP_MAC_ETH, false, {0}},      {ESP_MAC_BASE, false, {0}},          {ESP_MAC_EFUSE_FACTORY, false, {0}},
    {ESP_MAC_EFUSE_CUSTOM, false, {0}},
};

static struct mac_entry *mac_entry_of(esp_mac_type_t type) {
    for (size_t i = 0; i < sizeof mac_table / sizeof mac_table[0]; i++)
        if (mac_table[i].type == type) return &mac_table[i];
    ESP_LOGE(MAC_TAG, "%d mac type is incorrect (not found)", type);
    return NULL;
}

esp_err_t esp_efuse_mac_get_default(uint8_t *mac) {
    unsigned b[6];
    if (!mac) return ESP_ERR_INVALID_ARG;
    if (sscanf(CONFIG_HIL_BASE_MAC, "%x:%x:%x:%x:%x:%x", &b[0], &b[1], &b[2], &b[3], &b[4], &b[5]) != 6)
        return ESP_ERR_INVALID_MAC;
    for (int i = 0; i < 6; i++) mac[i] = (uint8_t)b[i];
    return ESP_OK;
}

esp_err_t esp_iface_mac_addr_set(const uint8_t *mac, esp_mac_type_t type) {
    if (!mac) {
        ESP_LOGE(MAC_TAG, "mac address param is NULL");
        return ESP_ERR_INVALID_ARG;
    }
    struct mac_entry *e = mac_entry_of(type);
    if (!e) return ESP_ERR_NOT_SUPPORTED;
    if (type == ESP_MAC_EFUSE_FACTORY || type == ESP_MAC_EFUSE_CUSTOM) {
        ESP_LOGE(MAC_TAG, "EFUSE MAC can not be set using this API");
        return ESP_ERR_INVALID_ARG;
    }
    if (type == ESP_MAC_BASE && (mac[0] & 0x01)) {
        ESP_LOGE(MAC_TAG, "Base MAC must be a unicast MAC");
        return ESP_ERR_INVALID_ARG;
    }
    memcpy(e->mac, mac, 6);
    e->set = true;
    return ESP_OK;
}

esp_err_t esp_base_mac_addr_set(const uint8_t *mac) { return esp_iface_mac_addr_set(mac, ESP_MAC_BASE); }

size_t esp_mac_addr_len_get(esp_mac_type_t type) {
    for (size_t i = 0; i < sizeof mac_table / sizeof mac_table[0]; i++)
        if (mac_table[i].type == type) return 6;
    return 0;
}

esp_err_t esp_base_mac_addr_get(uint8_t *mac) { return esp_read_mac(mac, ESP_MAC_BASE); }

esp_err_t esp_derive_local_mac(uint8_t *local_mac, const uint8_t *universal_mac) {
    if (!local_mac || !universal_mac) return ESP_ERR_INVALID_ARG;
    memcpy(local_mac, universal_mac, 6);
    for (int i = 0; i < 64; i++) {
        local_mac[0] = (uint8_t)(universal_mac[0] | 0x02);
        local_mac[0] ^= (uint8_t)(i << 2);
        if (memcmp(local_mac, universal_mac, 6) != 0) break;
    }
    return ESP_OK;
}

esp_err_t esp_read_mac(uint8_t *mac, esp_mac_type_t type) {
    if (!mac) {
        ESP_LOGE(MAC_TAG, "mac address param is NULL");
        return ESP_ERR_INVALID_ARG;
    }
    struct mac_entry *e = mac_entry_of(type);
    if (!e) return ESP_ERR_NOT_SUPPORTED;
    if (!e->set) {
        uint8_t base[6];
        if (type == ESP_MAC_EFUSE_CUSTOM) return ESP_ERR_NOT_SUPPORTED; /* no custom MAC burned */
        if (type == ESP_MAC_BASE || type == ESP_MAC_EFUSE_FACTORY) {
            esp_err_t err = esp_efuse_mac_get_default(e->mac);
            if (err != ESP_OK) return err;
        } else {
            esp_err_t err = esp_read_mac(base, ESP_MAC_BASE);
            if (err != ESP_OK) return err;
            memcpy(e->mac, base, 6);
            e->mac[5] = (uint8_t)(base[5] + (type == ESP_MAC_WIFI_SOFTAP ? 1 : type == ESP_MAC_BT ? 2 : type == ESP_MAC_ETH ? 3 : 0));
        }
        e->set = true;
    }
    memcpy(mac, e->mac, 6);
    return ESP_OK;
}
