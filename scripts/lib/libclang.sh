# shellcheck shell=bash
# Find libclang the way bindgen does (clang-sys 1.9, build/dynamic.rs and build/common.rs, with
# bindgen's default `runtime` feature), so scripts/setup.sh installs libclang-dev exactly when
# the fmi-sys / fmi build scripts would fail with "Unable to find libclang".
#
# clang-sys's search, which this file mirrors:
#   1. LIBCLANG_PATH set: only that path (a matching file, or a directory holding one);
#   2. else the bin/, lib/ and lib64/ folders of `llvm-config --prefix` ($LLVM_CONFIG_PATH, else
#      llvm-config on PATH), then every folder of LD_LIBRARY_PATH and LIBRARY_PATH, then the
#      globs /usr/local/llvm*/lib*, /usr/local/lib*/*/*, /usr/local/lib*/*, /usr/local/lib*,
#      /usr/lib*/*/*, /usr/lib*/*, /usr/lib* (which cover /usr/lib/llvm-N/lib, the multiarch
#      folders such as /usr/lib/x86_64-linux-gnu and everything the ldconfig cache lists
#      under /usr);
#   3. file names libclang.so, libclang-*.so, libclang.so.*, libclang-*.so.*, never one that
#      contains "-cpp." (libclang-cpp.so.14, the C++ library the base image ships, is not
#      the C API bindgen loads);
#   4. a candidate counts only if it is an ELF file of the build's class (64-bit here).
#
# Usage: source this file, then `libclang_find [ROOT]` prints the first library found (ROOT,
# default "/", prefixes the built-in globs only, so a test can point it at a fake tree) and
# returns 0, or prints nothing and returns 1.

# The file name patterns bindgen accepts (clang-sys `search_libclang_directories`, runtime).
LIBCLANG_NAMES=("libclang.so" "libclang-*.so" "libclang.so.*" "libclang-*.so.*")

# The built-in folder globs of clang-sys for Linux, in its order.
LIBCLANG_DIR_GLOBS=(
    "/usr/local/llvm*/lib*"
    "/usr/local/lib*/*/*"
    "/usr/local/lib*/*"
    "/usr/local/lib*"
    "/usr/lib*/*/*"
    "/usr/lib*/*"
    "/usr/lib*"
)

# True if FILE is an ELF shared object of 64-bit class (ELF magic, then EI_CLASS = 2).
libclang_is_elf64() {
    local head
    [ -f "$1" ] && [ -r "$1" ] || return 1
    head=$(head -c 5 -- "$1" 2>/dev/null | od -An -tx1 | tr -d ' \n')
    [ "$head" = "7f454c4602" ]
}

# True if the file name $1 is one bindgen accepts.
libclang_name_ok() {
    local pattern
    case "$1" in *-cpp.*) return 1 ;; esac
    for pattern in "${LIBCLANG_NAMES[@]}"; do
        # shellcheck disable=SC2053
        [[ $1 == $pattern ]] && return 0
    done
    return 1
}

# Print the first acceptable library in folder $1 (no recursion), return 1 if none.
libclang_in_dir() {
    local dir=$1 pattern file
    [ -d "$dir" ] || return 1
    for pattern in "${LIBCLANG_NAMES[@]}"; do
        for file in "$dir"/$pattern; do
            [ -e "$file" ] || continue
            libclang_name_ok "${file##*/}" || continue
            if libclang_is_elf64 "$file"; then
                printf '%s\n' "$file"
                return 0
            fi
        done
    done
    return 1
}

# Print the folders of a colon-separated list, one a line.
libclang_split_path() {
    local IFS=: part
    for part in $1; do [ -n "$part" ] && printf '%s\n' "$part"; done
}

libclang_find() {
    local root=${1:-/} dir glob llvm_config prefix
    root=${root%/}
    # 1. LIBCLANG_PATH: a file or a folder, and nothing else is searched.
    if [ -n "${LIBCLANG_PATH:-}" ]; then
        if [ -f "$LIBCLANG_PATH" ] && libclang_name_ok "${LIBCLANG_PATH##*/}" &&
            libclang_is_elf64 "$LIBCLANG_PATH"; then
            printf '%s\n' "$LIBCLANG_PATH"
            return 0
        fi
        libclang_in_dir "$LIBCLANG_PATH"
        return
    fi
    # 2a. llvm-config --prefix.
    llvm_config=${LLVM_CONFIG_PATH:-llvm-config}
    if prefix=$("$llvm_config" --prefix 2>/dev/null) && [ -n "$prefix" ]; then
        prefix=${prefix%%$'\n'*}
        for dir in "$prefix/bin" "$prefix/lib" "$prefix/lib64"; do
            libclang_in_dir "$dir" && return 0
        done
    fi
    # 2b. LD_LIBRARY_PATH and LIBRARY_PATH.
    while IFS= read -r dir; do
        libclang_in_dir "$dir" && return 0
    done < <(libclang_split_path "${LD_LIBRARY_PATH:-}"; libclang_split_path "${LIBRARY_PATH:-}")
    # 2c. The built-in globs, under ROOT.
    for glob in "${LIBCLANG_DIR_GLOBS[@]}"; do
        for dir in "$root"$glob; do
            libclang_in_dir "$dir" && return 0
        done
    done
    return 1
}
