#!/usr/bin/env bash
# The Blender test environment, .venv-blender/: CPython 3.11 with bpy 4.5 LTS from PyPI
# (Blender as a Python module, ~370 MB) and keyposes' dependencies, resolved against bpy's
# numpy pin (>= 1.26, < 2), which conflicts with the main environment's numpy 2. keyposes
# itself is not installed there: the tests take it from src/ (or from the packaged
# extension's own wheel). Prints the environment's python.
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${KEYPOSES_BLENDER_VENV:-.venv-blender}
if [ ! -x "$venv/bin/python" ]; then
    py=""
    for candidate in python3.11 python3 python; do
        if command -v "$candidate" >/dev/null \
                && [ "$("$candidate" -c 'import sys; print(sys.version_info[:2] == (3, 11))')" = True ]; then
            py=$candidate
            break
        fi
    done
    if [ -z "$py" ]; then
        echo "make_venv.sh: bpy 4.5 needs CPython 3.11; no python3.11 found" >&2
        exit 1
    fi
    "$py" -m venv "$venv"
fi
deps=$("$venv/bin/python" -c 'import tomllib; print(" ".join(
    tomllib.load(open("pyproject.toml", "rb"))["project"]["dependencies"]))')
# shellcheck disable=SC2086 # one word per requirement
"$venv/bin/python" -m pip install --quiet "bpy==4.5.*" $deps >&2
echo "$PWD/$venv/bin/python"
