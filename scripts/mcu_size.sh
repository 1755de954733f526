#!/usr/bin/env bash
# SPDX-License-Identifier: MIT
#
# Code size of the full controller in float on a Cortex-M4F: configures and builds
# benchmarks/mcu with benchmarks/mcu/cortex_m4f.cmake, then reports
#  - the size of the tick function poise_tick (arm-none-eabi-nm -S -C --size-sort), of the
#    controller's update() it calls, and of everything reachable from poise_tick through
#    direct calls and tail calls (the code one tick needs, libm included),
#  - the ELF's text/data/bss (arm-none-eabi-size),
#  - the compiler version,
#  - whether double-precision soft-float helpers (__aeabi_d*, __aeabi_*2d, libgcc's *df*) or
#    double libm functions are linked (there must be none: float math stays float),
#  - with --qemu: the result of running the program (semihosting build) on QEMU's
#    mps2-an386 Cortex-M4 board (needs qemu-system-arm).
#
#   scripts/mcu_size.sh [BUILD_DIR] [--json FILE] [--qemu]
#
# BUILD_DIR defaults to build/mcu in the repository (a relative path is taken from the
# current directory). Environment: POISE_ARM_TOOLCHAIN_PREFIX (default arm-none-eabi-, the
# tools on PATH; e.g. /opt/arm/bin/arm-none-eabi-), POISE_MCU_GENERATOR (default Ninja when
# ninja is installed), POISE_QEMU_SYSTEM_ARM (default qemu-system-arm). Exit status: 0 fine,
# 1 usage or build error, 2 double-precision code linked, 3 the QEMU run failed, 77 no
# arm-none-eabi-g++ (the CTest skip code).
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "${here}/.." && pwd)"

usage() {
  echo "usage: scripts/mcu_size.sh [BUILD_DIR] [--json FILE] [--qemu]" >&2
  exit 1
}

build_dir=""
json=""
qemu=0
while [[ $# -gt 0 ]]; do
  case "$1" in
    --json)
      [[ $# -ge 2 ]] || usage
      json="$2"
      shift 2
      ;;
    --json=*)
      json="${1#--json=}"
      shift
      ;;
    --qemu)
      qemu=1
      shift
      ;;
    -h|--help)
      sed -n '4,23p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'
      exit 0
      ;;
    -*)
      usage
      ;;
    *)
      [[ -z "${build_dir}" ]] || usage
      build_dir="$1"
      shift
      ;;
  esac
done
build_dir="${build_dir:-${root}/build/mcu}"

prefix="${POISE_ARM_TOOLCHAIN_PREFIX:-arm-none-eabi-}"
cxx="${prefix}g++"
if ! command -v "${cxx}" >/dev/null 2>&1; then
  echo "mcu_size.sh: ${cxx} not found; install the Debian packages gcc-arm-none-eabi" \
       "libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib (skipped)" >&2
  exit 77
fi
for tool in nm size objdump c++filt; do
  command -v "${prefix}${tool}" >/dev/null 2>&1 || { echo "mcu_size.sh: ${prefix}${tool} not found" >&2; exit 1; }
done
qemu_bin="${POISE_QEMU_SYSTEM_ARM:-qemu-system-arm}"
if [[ ${qemu} -eq 1 ]] && ! command -v "${qemu_bin}" >/dev/null 2>&1; then
  echo "mcu_size.sh: --qemu: ${qemu_bin} not found (Debian: qemu-system-arm)" >&2
  exit 1
fi
qemu_option=OFF
targets=(poise_mcu_tick)
if [[ ${qemu} -eq 1 ]]; then
  qemu_option=ON
  targets+=(poise_mcu_tick_qemu)
fi

generator_args=()
if [[ -n "${POISE_MCU_GENERATOR:-}" ]]; then
  generator_args=(-G "${POISE_MCU_GENERATOR}")
elif [[ ! -f "${build_dir}/CMakeCache.txt" ]] && command -v ninja >/dev/null 2>&1; then
  generator_args=(-G Ninja)
fi

# The cross build must not inherit the host build's compiler or flags (e.g. -fsanitize).
unset CC CXX CFLAGS CXXFLAGS CPPFLAGS LDFLAGS

echo "== configure and build benchmarks/mcu into ${build_dir}" >&2
if ! cmake -S "${root}/benchmarks/mcu" -B "${build_dir}" "${generator_args[@]}" \
       -DCMAKE_TOOLCHAIN_FILE="${root}/benchmarks/mcu/cortex_m4f.cmake" \
       -DPOISE_ARM_TOOLCHAIN_PREFIX="${prefix}" -DPOISE_MCU_QEMU="${qemu_option}" >&2; then
  echo "mcu_size.sh: configure failed" >&2
  exit 1
fi
if ! cmake --build "${build_dir}" --target "${targets[@]}" >&2; then
  echo "mcu_size.sh: build failed" >&2
  exit 1
fi
elf="${build_dir}/poise_mcu_tick.elf"
[[ -f "${elf}" ]] || { echo "mcu_size.sh: ${elf} was not produced" >&2; exit 1; }

compiler="$("${cxx}" --version | head -n 1)"
flags="$(sed -n 's/^CXX_FLAGS = //p' "${build_dir}/CMakeFiles/poise_mcu_tick.dir/flags.make" 2>/dev/null || true)"
if [[ -z "${flags}" && -f "${build_dir}/build.ninja" ]]; then
  flags="$(awk '/^build CMakeFiles\/poise_mcu_tick.dir\/main.cpp.obj/ {f = 1} f && /^  FLAGS = / {sub(/^  FLAGS = /, ""); print; exit}' "${build_dir}/build.ninja")"
fi

# ---- sizes -------------------------------------------------------------------------------
# Symbol sizes (mangled names: no spaces), for the call-graph walk below.
syms="$(mktemp)"
graph="$(mktemp)"
trap 'rm -f "${syms}" "${graph}"' EXIT
"${prefix}nm" -S --size-sort "${elf}" | awk 'NF == 4 && $3 ~ /^[tTwW]$/ {print $4, strtonum_hex($2)}
  function strtonum_hex(h,   i, n, c) { n = 0; h = tolower(h)
    for (i = 1; i <= length(h); ++i) { c = index("0123456789abcdef", substr(h, i, 1)) - 1; n = n * 16 + c }
    return n }' > "${syms}"

tick_line="$("${prefix}nm" -S -C --size-sort "${elf}" | grep -E ' poise_tick\(' | tail -n 1 || true)"
[[ -n "${tick_line}" ]] || { echo "mcu_size.sh: poise_tick not found in ${elf}" >&2; exit 1; }
tick_size=$((16#$(awk '{print $2}' <<<"${tick_line}")))
update_line="$("${prefix}nm" -S -C --size-sort "${elf}" | grep -E 'LateralSteppingController<float[,>][^(]*>::update\(' | tail -n 1 || true)"
[[ -n "${update_line}" ]] || { echo "mcu_size.sh: LateralSteppingController<float>::update not found in ${elf}" >&2; exit 1; }
update_size=$((16#$(awk '{print $2}' <<<"${update_line}")))

# Direct calls and tail calls (b*, bl) to a symbol's start, per function: "caller callee".
"${prefix}objdump" -d --no-show-raw-insn "${elf}" | awk -F'\t' '
  /^[0-9a-f]+ <[^>]+>:$/ { cur = $0; sub(/^[0-9a-f]+ </, "", cur); sub(/>:$/, "", cur); next }
  cur != "" && NF >= 3 && $2 ~ /^b/ && $3 ~ /<[^>+]+>$/ {
    callee = $3; sub(/^.*</, "", callee); sub(/>$/, "", callee)
    if (callee != cur) print cur, callee
  }' | sort -u > "${graph}"

tick_mangled="$(awk '$1 ~ /poise_tick/ {print $1; exit}' "${syms}")"
# Reachable set from poise_tick, with sizes; "poise" = poise and Eigen code, "runtime" = the rest.
reach="$(awk -v start="${tick_mangled}" '
  FNR == NR { size[$1] = $2; next }
  { edges[$1] = edges[$1] " " $2 }
  END {
    queue[0] = start; seen[start] = 1; n = 1
    for (i = 0; i < n; ++i) {
      k = split(edges[queue[i]], out, " ")
      for (j = 1; j <= k; ++j) if (!(out[j] in seen)) { seen[out[j]] = 1; queue[n++] = out[j] }
    }
    for (i = 0; i < n; ++i) print size[queue[i]] + 0, queue[i]
  }' "${syms}" "${graph}" | sort -rn)"
reach_count="$(wc -l <<<"${reach}")"
reach_total="$(awk '{s += $1} END {print s + 0}' <<<"${reach}")"
reach_poise="$(awk '$2 ~ /poise|Eigen/ {s += $1} END {print s + 0}' <<<"${reach}")"
reach_runtime=$((reach_total - reach_poise))

read -r text data bss <<<"$("${prefix}size" "${elf}" | awk 'NR == 2 {print $1, $2, $3}')"

# ---- double precision --------------------------------------------------------------------
all_names="$("${prefix}nm" "${elf}" | awk '{print $NF}')"
double_helpers="$(grep -E '^(__aeabi_d[a-z0-9_]*|__aeabi_[a-z0-9]*2d|__[a-z]+df[0-9a-z]*)$' <<<"${all_names}" | sort -u | tr '\n' ' ' | sed 's/ $//' || true)"
double_libm="$(grep -E '^(sin|cos|tan|asin|acos|atan|atan2|sinh|cosh|tanh|exp|exp2|expm1|log|log2|log10|log1p|pow|sqrt|cbrt|hypot|fmod|floor|ceil|round|trunc|fabs|copysign|fmin|fmax|ldexp|frexp|scalbn|__ieee754_[a-z0-9_]*[^f]|__kernel_[a-z0-9_]*[^f])$' <<<"${all_names}" | sort -u | tr '\n' ' ' | sed 's/ $//' || true)"

# ---- QEMU run (optional) -------------------------------------------------------------------
qemu_result="not run"
if [[ ${qemu} -eq 1 ]]; then
  echo "== run ${build_dir}/poise_mcu_tick_qemu.elf on ${qemu_bin} -machine mps2-an386" >&2
  qemu_log="${build_dir}/poise_mcu_tick_qemu.log"
  qemu_cmd=("${qemu_bin}" -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none
            -serial none -semihosting-config "enable=on,target=native"
            -kernel "${build_dir}/poise_mcu_tick_qemu.elf")
  if command -v timeout >/dev/null 2>&1; then qemu_cmd=(timeout 300 "${qemu_cmd[@]}"); fi
  qemu_rc=0
  "${qemu_cmd[@]}" > "${qemu_log}" 2>&1 || qemu_rc=$?
  sed 's/^/  /' "${qemu_log}" >&2
  if [[ ${qemu_rc} -eq 0 ]] && grep -q '^poise_mcu_tick: ok' "${qemu_log}"; then
    qemu_result="ok"
  else
    qemu_result="failed (exit ${qemu_rc})"
  fi
fi

# ---- report ------------------------------------------------------------------------------
echo "poise on Cortex-M4F (float): ${elf}"
echo "compiler:       ${compiler}"
echo "compile flags:  ${flags}"
printf '%-34s %8d bytes\n' "tick function poise_tick (nm -S):" "${tick_size}"
printf '%-34s %8d bytes\n' "LateralSteppingController::update:" "${update_size}"
printf '%-34s %8d bytes in %d functions (poise + Eigen %d, libm/libc %d)\n' \
  "reachable from poise_tick:" "${reach_total}" "${reach_count}" "${reach_poise}" "${reach_runtime}"
printf '%-34s text %d, data %d, bss %d bytes\n' "ELF (arm-none-eabi-size):" "${text}" "${data}" "${bss}"
echo "largest functions reachable from poise_tick:"
head -n 12 <<<"${reach}" | while read -r size name; do
  printf '  %6d  %s\n' "${size}" "$("${prefix}c++filt" "${name}")"
done
echo "double-precision soft-float helpers: ${double_helpers:-none}"
echo "double-precision libm functions:     ${double_libm:-none}"
echo "QEMU run (mps2-an386):               ${qemu_result}"

if [[ -n "${json}" ]]; then
  esc() { sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' <<<"$1"; }
  list_json() {
    local out="" item
    for item in $1; do out="${out:+${out}, }\"$(esc "${item}")\""; done
    echo "[${out}]"
  }
  mkdir -p "$(dirname "${json}")"
  cat > "${json}" <<EOF
{
  "target": "cortex-m4f",
  "elf": "$(esc "${elf}")",
  "compiler": "$(esc "${compiler}")",
  "compile_flags": "$(esc "${flags}")",
  "tick_function": "poise_tick",
  "tick_function_bytes": ${tick_size},
  "update_bytes": ${update_size},
  "reachable_from_tick": {"functions": ${reach_count}, "bytes": ${reach_total}, "poise_eigen_bytes": ${reach_poise}, "runtime_bytes": ${reach_runtime}},
  "elf_size": {"text": ${text}, "data": ${data}, "bss": ${bss}},
  "double_soft_float_helpers": $(list_json "${double_helpers}"),
  "double_libm_functions": $(list_json "${double_libm}"),
  "qemu_run": "$(esc "${qemu_result}")"
}
EOF
  echo "wrote ${json}"
fi

if [[ -n "${double_helpers}" || -n "${double_libm}" ]]; then
  echo "mcu_size.sh: double-precision code is linked (float math must stay float); called from:" >&2
  for name in ${double_helpers} ${double_libm}; do
    awk -v callee="${name}" '$2 == callee {print $1}' "${graph}"
  done | sort -u | grep -E '^(_Z|main$)' | "${prefix}c++filt" | sed 's/^/  /' >&2 || true
  echo "mcu_size.sh: see ${build_dir}/poise_mcu_tick.map for the archive members" >&2
  exit 2
fi
if [[ "${qemu_result}" == failed* ]]; then
  echo "mcu_size.sh: the QEMU run failed; see ${build_dir}/poise_mcu_tick_qemu.log" >&2
  exit 3
fi
