## dependencies as the IDF Component Manager reads them
dependencies:
  idf: ">=5.0"
  protocol_examples_common:
    path: ${IDF_PATH}/examples/common_components/protocol_examples_common
  blinker:
    path: ../deps/blinker
  only_c3:
    path: ../deps/only_c3
    rules:
      - if: "target in [esp32c3, esp32h2]"
  future:
    path: ../deps/future
    rules:
      - if: "idf_version >=6.0"
