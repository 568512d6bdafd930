## an app written for ESP-IDF 6.1: the build follows the nearest version meeting the constraint
dependencies:
  idf: ">=6.1"
