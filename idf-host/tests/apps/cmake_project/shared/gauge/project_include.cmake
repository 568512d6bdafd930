# Read by project() before any component's CMakeLists.txt, as on ESP-IDF.
set(GAUGE_OFFSET 100)
