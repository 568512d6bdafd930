/* an example of the library: not part of the build */
#error examples are not built
