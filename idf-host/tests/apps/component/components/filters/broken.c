#error "broken.c is excluded by EXCLUDE_SRCS"
