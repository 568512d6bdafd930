# idf-host: ESP-IDF's protocol_examples_common. The host runtime provides example_connect() and
# example_disconnect() (csrc/examples_common.c) and their options (kconfig/Kconfig.examples), so
# a build that names this directory (EXTRA_COMPONENT_DIRS, an idf_component.yml path) or the
# component (REQUIRES) gets the runtime's: this file is not read.
idf_component_register()
