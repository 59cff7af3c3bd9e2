# Sourced by tools/test.sh and .ci/run: every build of skylut's own crates goes through
# clippy-driver (rustc with clippy's lints; the dependencies still build with rustc), with
# warnings denied, so that one build both lints (what `cargo clippy --all-targets -- -D warnings`
# checks) and compiles, instead of clippy checking the whole dependency tree a second time.
# Without clippy installed (`rustup component add clippy`) builds are plain and lints unchecked.
# Any cargo command run with this environment reuses those builds; one run without it rebuilds
# skylut's crates (not the dependencies).
if command -v clippy-driver >/dev/null 2>&1 && clippy-driver --version >/dev/null 2>&1; then
    export RUSTC_WORKSPACE_WRAPPER=clippy-driver
    # cargo-clippy's own way of handing clippy-driver its arguments: `-D warnings`.
    export CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__"
    SKYLUT_LINTS=clippy
else
    unset RUSTC_WORKSPACE_WRAPPER CLIPPY_ARGS
    SKYLUT_LINTS=none
fi
