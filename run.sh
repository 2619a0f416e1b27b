#!/usr/bin/env bash
# Set up the project's virtual environment (.venv, reused when up to date) and
# run one job in it:
#   ./run.sh main [ARGS]   the main job on the bundled example
#   ./run.sh test [ARGS]   the whole test suite (ARGS go to pytest)
#   ./run.sh setup         only the set-up
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")"

job="${1:-}"
[ $# -gt 0 ] && shift
case "$job" in
  main|test|setup) ;;
  *) echo "usage: ./run.sh main|test|setup [ARGS]" >&2; exit 2 ;;
esac

venv=.venv
python="${PYTHON:-python3}"
# The project is reinstalled only when its packaging, its compiled code (the engine, the CSV text, the reader), its
# executables (bin/: installed as copies) or its set of packages changes.
key=$( (cat setup.py package.xml snake_statics_core/*/*.c snake_statics_core/*/*.h bin/*; ls -d ./*/__init__.py) | sha256sum | cut -c1-16)
stamp="$venv/.snake-statics-installed-$key"
if [ ! -x "$venv/bin/python" ]; then
  echo "setting up $venv (first run only)" >&2
  "$python" -m venv "$venv"
fi
if [ ! -f "$stamp" ]; then
  # the compiled engine is built with the package: say in one line what is missing, before pip's pages
  compiler="${CC:-}"
  if [ -z "$compiler" ]; then
    for c in cc gcc clang; do command -v "$c" >/dev/null 2>&1 && { compiler="$c"; break; }; done
  fi
  if [ -z "$compiler" ] || ! command -v "${compiler%% *}" >/dev/null 2>&1; then
    echo "error: no C compiler (${compiler:-cc, gcc or clang} not found): snake-statics builds its compiled engine with the package; install one, e.g. 'apt install gcc python3-dev'" >&2
    exit 1
  fi
  headers=$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["include"])')
  if [ ! -f "$headers/Python.h" ]; then
    echo "error: Python's headers are missing ($headers/Python.h): snake-statics builds its compiled engine with the package; install them, e.g. 'apt install python3-dev'" >&2
    exit 1
  fi
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -e '.[ros,plot,test]'
  rm -f "$venv"/.snake-statics-installed-*
  touch "$stamp"
fi

case "$job" in
  setup) echo "environment ready: $venv" ;;
  main) exec "$venv/bin/snake-statics" demo "$@" ;;
  test) exec "$venv/bin/python" -m pytest "$@" ;;
esac
