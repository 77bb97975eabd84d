# alignlab recipes. `just` is optional: the README's two commands work without it.

default: test

# Build everything (debug).
build:
    cargo build --workspace --all-targets

# The test suite (the README's test command).
test:
    cargo test --workspace

# Formatting and lints, as CI runs them.
lint:
    cargo fmt --all -- --check
    cargo clippy --workspace --all-targets -- -D warnings

# Reproduce the paper into reports/ (the README's main command).
report:
    cargo run --release -- report

# Fail if the committed reports/ is stale.
check-report:
    cargo run --release -- report --check

# Criterion benchmarks (medians go into BENCHMARKS.md).
bench:
    cargo bench --workspace

# Everything CI runs.
ci:
    bash .ci/run
