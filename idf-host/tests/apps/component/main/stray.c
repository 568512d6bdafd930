#error "stray.c is not in main/CMakeLists.txt's SRCS and must not be compiled"
