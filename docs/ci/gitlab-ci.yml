# docs/ci/gitlab-ci.yml — .gitlab-ci.yml of a firmware repository: the app at its root (as
# idf-host/examples/robotat-idf-app), its scenarios in hil/scenarios/. Three shards of a
# 20-seed sweep, each checked for determinism, then one merged result and its JUnit report.
stages: [hil, merge]
variables:
  # the rig: replace with where the rig's repository lives
  HIL_RIG_URL: https://gitlab.com/robotat-lab/hil-rig.git
default:
  image: rust:1-bookworm
  before_script:
    - git clone --depth 1 "$HIL_RIG_URL" rig
    - rig/scripts/setup
    - cargo build --release -p hil-runner --manifest-path rig/Cargo.toml
hil:
  stage: hil
  parallel: 3
  script:
    - >-
      rig/target/release/hil-runner run hil/scenarios --firmware idf:. --seeds 1..20
      --jobs 2 --check-determinism --shard "$CI_NODE_INDEX/$CI_NODE_TOTAL"
      --out "hil-runs-$CI_NODE_INDEX"
  artifacts:
    when: always
    paths:
      - hil-runs-*/
merge:
  stage: merge
  when: always
  needs: [hil]
  script:
    - rig/target/release/hil-runner merge merged hil-runs-*
  artifacts:
    when: always
    paths:
      - merged/
    reports:
      junit: merged/junit.xml
