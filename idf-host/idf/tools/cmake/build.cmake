# idf-host: ESP-IDF's build properties (idf_build_get_property / idf_build_set_property) with
# the host's values, and the names of ESP-IDF's own components, which the host runtime stands
# in for: each is an INTERFACE target (__idf_<name>, idf::<name>), so REQUIRES of them resolve.

function(idf_build_set_property property value)
    cmake_parse_arguments(_ "APPEND" "" "" ${ARGN})
    if(__APPEND)
        set_property(GLOBAL APPEND PROPERTY __IDF_BUILD_${property} ${value})
    else()
        set_property(GLOBAL PROPERTY __IDF_BUILD_${property} ${value})
    endif()
endfunction()

function(idf_build_get_property var property)
    cmake_parse_arguments(_ "GENERATOR_EXPRESSION" "" "" ${ARGN})
    get_property(value GLOBAL PROPERTY __IDF_BUILD_${property})
    set(${var} "${value}" PARENT_SCOPE)
endfunction()

# ESP-IDF 5.2's and master's components: what an app may name in REQUIRES.
set(HIL_IDF_COMPONENT_NAMES
    app_trace app_update bootloader bootloader_support bt cmock console cxx driver efuse esp-tls
    esp_adc esp_app_format esp_asrc_adapter esp_blockdev esp_blockdev_util esp_bootloader_format
    esp_coex esp_common esp_driver_ana_cmpr esp_driver_bitscrambler esp_driver_cam
    esp_driver_cordic esp_driver_dac esp_driver_dma esp_driver_gpio esp_driver_gptimer
    esp_driver_i2c esp_driver_i2s esp_driver_i3c esp_driver_isp esp_driver_jpeg esp_driver_ledc
    esp_driver_mcpwm esp_driver_parlio esp_driver_pcnt esp_driver_ppa esp_driver_rmt
    esp_driver_sd_intf esp_driver_sdio esp_driver_sdm esp_driver_sdmmc esp_driver_sdspi
    esp_driver_spi esp_driver_touch_sens esp_driver_tsens esp_driver_twai esp_driver_uart
    esp_driver_usb_serial_jtag esp_eth esp_event esp_gdbstub esp_hal_ana_cmpr esp_hal_ana_conv
    esp_hal_asrc esp_hal_cam esp_hal_clock esp_hal_cordic esp_hal_debug_assist esp_hal_dma
    esp_hal_emac esp_hal_gpio esp_hal_gpspi esp_hal_i2c esp_hal_i2s esp_hal_i3c
    esp_hal_ieee802154 esp_hal_jpeg esp_hal_lcd esp_hal_ledc esp_hal_mcpwm esp_hal_mspi
    esp_hal_parlio esp_hal_pcnt esp_hal_pmu esp_hal_ppa esp_hal_regi2c esp_hal_rmt
    esp_hal_rtc_timer esp_hal_sd esp_hal_security esp_hal_systimer esp_hal_timg
    esp_hal_touch_sens esp_hal_twai esp_hal_uart esp_hal_usb esp_hal_wdt esp_hid
    esp_http_client esp_http_server esp_https_ota esp_https_server esp_hw_support esp_lcd
    esp_libc esp_local_ctrl esp_mm esp_netif esp_netif_stack esp_partition esp_phy esp_pm
    esp_psram esp_ringbuf esp_riscv_trace esp_rom esp_security esp_stdio esp_system esp_tee
    esp_timer esp_trace esp_usb_cdc_rom_console esp_wifi espcoredump esptool_py fatfs freertos
    hal heap http_parser idf_test ieee802154 json linux log lwip mbedtls mqtt newlib nvs_flash
    nvs_sec_provider openthread partition_table perfmon protobuf-c protocomm pthread riscv rt
    sdmmc soc spi_flash spiffs tcp_transport touch_element ulp unity usb vfs wear_levelling
    wifi_provisioning wpa_supplicant xtensa
    # ESP-IDF's examples' common component: the runtime provides example_connect()
    protocol_examples_common)

set(IDF_TARGET esp32)
# the ESP-IDF version of the build (CONFIG_HIL_IDF_VERSION, resolved by idf-host before CMake runs)
set(IDF_VER "${HIL_IDF_VER}")
set(IDF_VERSION_MAJOR ${HIL_IDF_VERSION_MAJOR})
set(IDF_VERSION_MINOR ${HIL_IDF_VERSION_MINOR})
set(IDF_VERSION_PATCH ${HIL_IDF_VERSION_PATCH})
set(ENV{IDF_TARGET} esp32)
idf_build_set_property(IDF_PATH "${IDF_PATH}")
idf_build_set_property(IDF_TARGET esp32)
idf_build_set_property(IDF_TARGET_ARCH xtensa)
idf_build_set_property(IDF_VER "${IDF_VER}")
idf_build_set_property(IDF_VERSION_MAJOR ${IDF_VERSION_MAJOR})
idf_build_set_property(IDF_VERSION_MINOR ${IDF_VERSION_MINOR})
idf_build_set_property(IDF_VERSION_PATCH ${IDF_VERSION_PATCH})
idf_build_set_property(MINIMAL_BUILD OFF)
idf_build_set_property(COMPILE_OPTIONS "")
idf_build_set_property(C_COMPILE_OPTIONS "")
# ESP-IDF's default definitions (build.cmake's __build_set_default_build_specifications): with
# _GNU_SOURCE the C library declares its GNU extensions (strcasestr, asprintf, …), as newlib does
idf_build_set_property(COMPILE_DEFINITIONS "_GNU_SOURCE")
idf_build_set_property(__COMPONENT_TARGETS "")
