version: "1.0.0"
dependencies:
  helper:
    path: ../helper
