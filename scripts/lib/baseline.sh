# Sourced by the scripts that compare this tree with a baseline commit. `baseline_build COMMIT`
# exports the commit with `git archive` into target/baseline/<short>/ and builds its
# photon-trace and photon-balance there, with its own target directory and its release profile
# (how it shipped; the first build compiles its dependencies: minutes). Nothing of it is
# committed. Sets `short` (the commit's short hash) and `old` (the directory of its binaries).
baseline_build() {
    local commit src
    commit=$(git rev-parse --verify "$1^{commit}")
    short=${commit:0:7}
    src=target/baseline/$short
    if [ ! -f "$src/Cargo.toml" ]; then
        rm -rf "$src"
        mkdir -p "$src"
        git archive "$commit" | tar -x -C "$src"
    fi
    (cd "$src" && CARGO_TARGET_DIR=target cargo build --release -q -p photon-trace -p photon-balance)
    old=$src/target/release
}
