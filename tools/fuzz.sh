#!/usr/bin/env bash
# A fuzz campaign: runs cargo-fuzz targets of fuzz/ (scene_file, table_file, manifest) for SECONDS
# each, starting from the committed corpus fuzz/corpus/TARGET.tar.xz (seeded on its first run with the
# project's real scene files, tables or manifests), then minimises it with what the run found
# (libFuzzer's -merge=1: the fewest inputs that keep every feature reached), so the corpus stays
# small enough to commit; the suite replays every file of
# it on every test run (tests/suite/hard_cases_files.rs), so CI meets what the campaign found.
# Prints libFuzzer's final statistics and appends one line of JSON per target to
# target/fuzz-campaigns.jsonl: seconds, executions, coverage (edges, features), corpus files and
# bytes before and after, crashes. A crash's input is kept in target/fuzz-artifacts/ and the
# script exits non-zero. Needs the nightly toolchain; installs cargo-fuzz if missing. Builds with
# debug assertions and without a sanitizer (the code under test is safe Rust; the targets look for
# panics, overflows and runaway allocations).
#   tools/fuzz.sh SECONDS [TARGET ...]     (every target when none is named; default 600 s)
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-600}"
shift || true
targets=("$@")
[ ${#targets[@]} -eq 0 ] && targets=(scene_file table_file manifest)
command -v cargo-fuzz >/dev/null || cargo install cargo-fuzz --locked
mkdir -p target/fuzz-artifacts
status=0
for target in "${targets[@]}"; do
    # The corpus is committed as one xz-compressed tar a target (a few hundred inputs, most of
    # them near-copies of the seeds, compress 100-fold); it is unpacked here and packed again
    # after the run, deterministically (names sorted, no dates or owners).
    archive="fuzz/corpus/$target.tar.xz"
    corpus="$(mktemp -d)"
    if [ -f "$archive" ]; then
        tar -xJf "$archive" -C "$corpus"
    else
        mkdir -p fuzz/corpus
        case "$target" in
            scene_file) cp tests/scenes/*.toml "$corpus/"; cp luts/earth.toml "$corpus/golden-earth.toml" ;;
            table_file) cp luts/earth/transmittance.exr luts/earth/irradiance.exr luts/earth/transfer.exr "$corpus/" ;;
            manifest) cp luts/earth/manifest.json "$corpus/earth.json"; cp luts/mars/manifest.json "$corpus/mars.json" ;;
            *) echo "unknown target $target: scene_file, table_file or manifest" >&2; exit 2 ;;
        esac
    fi
    files_before=$(find "$corpus" -type f | wc -l)
    bytes_before=$(du -sb "$corpus" | cut -f1)
    artifacts_before=$(find target/fuzz-artifacts -name "$target-*" | wc -l)
    found="$(mktemp -d)"
    log="target/fuzz-$target.log"
    echo "== fuzzing $target for $seconds s from $files_before files ($archive)" >&2
    crashed=0
    cargo +nightly fuzz run -s none -a "$target" "$found" "$corpus" -- \
        -max_total_time="$seconds" -rss_limit_mb=2048 -malloc_limit_mb=1024 -print_final_stats=1 \
        -artifact_prefix="target/fuzz-artifacts/$target-" 2>&1 | tee "$log" >&2 || crashed=1
    echo "== minimising $corpus with what the run found: the fewest files that keep its coverage" >&2
    merged="$(mktemp -d)"
    cargo +nightly fuzz run -s none -a "$target" "$merged" "$corpus" "$found" -- -merge=1 \
        -rss_limit_mb=2048 -malloc_limit_mb=1024 >/dev/null 2>&1 || true
    if [ -n "$(ls -A "$merged")" ]; then
        rm -rf "$corpus"
        corpus="$merged"
    fi
    rm -rf "$found"
    executions=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
    last=$(grep -E '#[0-9]+.*cov: [0-9]+ ft: [0-9]+' "$log" | tail -1)
    edges=$(echo "$last" | sed -E 's/.*cov: ([0-9]+).*/\1/')
    features=$(echo "$last" | sed -E 's/.*ft: ([0-9]+).*/\1/')
    crashes=$(( $(find target/fuzz-artifacts -name "$target-*" | wc -l) - artifacts_before ))
    [ "$crashed" = 1 ] && [ "$crashes" = 0 ] && crashes=1
    files_after=$(find "$corpus" -type f | wc -l)
    bytes_after=$(du -sb "$corpus" | cut -f1)
    (cd "$corpus" && find . -type f -printf '%P\n' | LC_ALL=C sort |
        tar --owner=0 --group=0 --numeric-owner --mtime=@0 -cf - -T - | xz -9e) > "$archive.new"
    mv "$archive.new" "$archive"
    rm -rf "$corpus"
    printf '{"target":"%s","seconds":%s,"executions":%s,"edges":%s,"features":%s,"corpus_files_before":%s,"corpus_bytes_before":%s,"corpus_files_after":%s,"corpus_bytes_after":%s,"archive_bytes":%s,"crashes":%s,"date":"%s","commit":"%s"}\n' \
        "$target" "$seconds" "${executions:-0}" "${edges:-0}" "${features:-0}" "$files_before" "$bytes_before" "$files_after" "$bytes_after" "$(wc -c < "$archive")" "$crashes" \
        "$(date -u +%FT%TZ)" "$(git rev-parse --short HEAD)" | tee -a target/fuzz-campaigns.jsonl
    [ "$crashes" = 0 ] || status=1
done
exit $status
