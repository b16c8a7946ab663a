#!/usr/bin/env bash
# Runs every fuzz target (or those in $TARGETS) for SECONDS (default 600), JOBS at a time
# (default 2), each seeded with
# its corpus and the repository's files of its kind (the folders of `adverb_fuzz::TARGETS`),
# then minimises the corpus. Prints one line a target: executions, coverage, slowest input,
# peak memory. Crashes are left in engine/fuzz/artifacts/<target>/.
# Needs a nightly toolchain and `cargo install cargo-fuzz`; run from anywhere in the checkout.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-600}
jobs=${JOBS:-2}
logs=target/fuzz-logs
mkdir -p "$logs"

seeds() {
    case "$1" in
        csv) echo motions tests/golden ;;
        h2h) echo motions ;;
        scr) echo tests/fixtures/kondo ;;
        studio_messages) echo engine/fuzz/seeds/studio_messages ;;
        bvh) echo tests/fixtures/bvh ;;
        chain) echo tests/golden ;;
        rules) echo effect-specs/rules tests/fixtures/shy-robot ;;
        rules_turns) echo engine/fuzz/seeds/rules_turns ;;
        rule_tests) echo effect-specs/rules/tests tests/fixtures/shy-robot ;;
        spec) echo effect-specs tests/fixtures/specs ;;
        robot) echo motions/robots ;;
        urdf) echo motions/robots ;;
        dynamixel_line) echo engine/fuzz/seeds/dynamixel_line ;;
        plugin) echo target/plugin-build/wasm32-unknown-unknown/plugin tests/fixtures/v0.1-plugin ;;
        aiml_load) echo effect-specs/aiml tests/aiml ;;
        aiml_input) echo tests/aiml ;;
        rcb1_reply) ;;
    esac
}

# User input is a line: longer inputs only make each run slow.
max_len() {
    case "$1" in
        aiml_input) echo 512 ;;
        studio_messages) echo 4096 ;;
        rules_turns | rule_tests) echo 16384 ;;
        *) echo 65536 ;;
    esac
}

run() {
    local target=$1
    mkdir -p "engine/fuzz/corpus/$target"
    # shellcheck disable=SC2046
    cargo +nightly fuzz run -O --fuzz-dir engine/fuzz "$target" "engine/fuzz/corpus/$target" \
        $(for d in $(seeds "$target"); do [ -d "$d" ] && echo "$d"; done) -- \
        -max_total_time="$seconds" -timeout=10 -rss_limit_mb=4096 -max_len="$(max_len "$target")" \
        -print_final_stats=1 > "$logs/$target.log" 2>&1 || echo "$target: FAILED (see $logs/$target.log)"
    cargo +nightly fuzz cmin -O --fuzz-dir engine/fuzz "$target" > "$logs/$target.cmin.log" 2>&1 || true
    local execs cov slow rss
    execs=$(grep -oP 'stat::number_of_executed_units:\s+\K[0-9]+' "$logs/$target.log" || echo "?")
    cov=$(grep -oP '#[0-9]+\s+(DONE|pulse|NEW|REDUCE).*?cov: \K[0-9]+' "$logs/$target.log" | tail -1 || echo "?")
    slow=$(grep -oP 'stat::slowest_unit_time_sec:\s+\K[0-9]+' "$logs/$target.log" || echo "?")
    rss=$(grep -oP 'stat::peak_rss_mb:\s+\K[0-9]+' "$logs/$target.log" || echo "?")
    echo "$target: $execs executions, coverage $cov edges, slowest input ${slow} s, peak ${rss} MB"
}

targets=${TARGETS:-$(sed -n 's/^name = "\([a-z0-9_]*\)"$/\1/p' engine/fuzz/Cargo.toml | grep -v '^adverb')}
cargo +nightly fuzz build -O --fuzz-dir engine/fuzz
export -f run seeds max_len
export seconds logs
printf '%s\n' $targets | xargs -P "$jobs" -I{} bash -c 'run {}'
