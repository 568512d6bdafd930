#error "unused.c is not listed in SRCS"
