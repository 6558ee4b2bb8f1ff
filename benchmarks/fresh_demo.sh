#!/usr/bin/env bash
# The README's first command as a new user meets it: a fresh clone of this checkout's HEAD in
# a fresh venv, with every cache empty (pip, uv, Numba, matplotlib, bytecode), timed end to end.
#   bash benchmarks/fresh_demo.sh        (prints the load, the total seconds and the demo's last lines)
set -eu
repo=$(git -C "$(dirname "$0")" rev-parse --show-toplevel)
d=$(mktemp -d "${TMPDIR:-/tmp}/fresh-demo.XXXX")
trap 'rm -rf "$d"' EXIT
git clone -q "$repo" "$d/repo"
python3 -m venv "$d/venv"
cd "$d/repo"
unset PYTHONDONTWRITEBYTECODE NUMBA_CACHE_DIR
export HOME="$d/home" XDG_CACHE_HOME="$d/cache" MPLCONFIGDIR="$d/mpl" UV_CACHE_DIR="$d/uv" \
    PIP_CACHE_DIR="$d/pip" MPLBACKEND=Agg
mkdir -p "$HOME"
source "$d/venv/bin/activate"
echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
start=$(date +%s.%N)
rc=0
bash -c 'pip install -q uv && uv pip install -q -e ".[plot]" && keyposes demo' \
    > "$d/out.txt" 2>&1 || rc=$?
end=$(date +%s.%N)
echo "exit $rc, $(python3 -c "print(f'{$end - $start:.1f}')") s; load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
tail -3 "$d/out.txt"
test -s keyposes-demo.png && echo "keyposes-demo.png written"
exit $rc
