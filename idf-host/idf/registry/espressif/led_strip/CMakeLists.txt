# The host's espressif/led_strip (the ESP Component Registry's LED strip driver, API of 2.x and
# 3.0.x): what a registry dependency on it in an app's idf_component.yml resolves to. Each refresh
# hands the colours to the runtime (csrc/leds.c): a log line, and the rig on the virtual clock.
idf_component_register(SRCS "src/led_strip_host.c"
                       INCLUDE_DIRS "include"
                       PRIV_INCLUDE_DIRS "${HIL_RUNTIME_DIR}/csrc"
                       REQUIRES driver)
