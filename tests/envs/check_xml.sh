#!/usr/bin/env bash
# `plex envs xml` for every registered task, each file compiled by MuJoCo's own mujoco-compile
# (Debian's libmujoco-samples): the scenes open outside plex. Usage: check_xml.sh PLEX_ENVS WORKDIR
set -euo pipefail
plex_envs=$1
work=$2
rm -rf "$work" && mkdir -p "$work"
compile=$(command -v mujoco-compile || true)
if [ -z "$compile" ]; then
  echo "check_xml: mujoco-compile not found (scripts/install-deps.sh installs libmujoco-samples)" >&2
  exit 1
fi
"$plex_envs" xml --tasks all --out-dir "$work/xml" > "$work/xml.log"
tasks=$("$plex_envs" list | awk 'NR > 1 && ($2 == "sawyer" || $2 == "panda") { print $1 }')
n=0
for t in $tasks; do
  f="$work/xml/$t.xml"
  [ -f "$f" ] || { echo "check_xml: no MJCF written for $t" >&2; exit 1; }
  if ! "$compile" "$f" "$work/$t.mjb" > "$work/$t.log" 2>&1 || [ ! -s "$work/$t.mjb" ]; then
    echo "check_xml: mujoco-compile failed on $f:" >&2
    cat "$work/$t.log" >&2
    exit 1
  fi
  n=$((n + 1))
done
[ "$n" -gt 0 ] || { echo "check_xml: no tasks listed" >&2; exit 1; }
echo "check_xml: $n of $n task scenes compile with mujoco-compile"
