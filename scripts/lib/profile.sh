# Sourced by the scripts that build and run the tools. They use the tools as shipped: the
# release-lto profile (Cargo.toml: fat LTO, one codegen unit). PROFILE=release builds quicker
# (about a minute less of linking a tool here) and runs 3 to 12% slower; CI uses it, as its test
# build already holds those binaries.
profile=${PROFILE:-release-lto}
case $profile in
    release | release-lto) ;;
    *)
        echo "$0: PROFILE must be release or release-lto, not '$profile'" >&2
        exit 2
        ;;
esac
bin=target/$profile
