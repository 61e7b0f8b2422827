#!/usr/bin/env bash
# check_host_layers.sh — the host tool's folders include only what lies below
# them (host/host.mk draws the layers). Prints each include that breaks the
# order and exits 1; silent and 0 when the tree keeps it.
set -euo pipefail
cd "$(dirname "$0")/.."

# folder: the folders its files may include from (its own among them)
declare -A allowed=(
  [core]="core"
  [io]="core io"
  [vision]="core io vision"
  [calib]="core io vision calib"
  [sim]="core io vision sim"
  [report]="core io vision calib sim report"
  [capture]="core io vision capture"
  [cli]="core io vision calib sim report capture cli"
)

bad=0
for dir in host/src/*/; do
  layer=$(basename "$dir")
  if [ -z "${allowed[$layer]+x}" ]; then
    echo "host/src/$layer: a folder the layers do not name (tools/check_host_layers.sh, host/host.mk)" >&2
    bad=1
    continue
  fi
  while IFS= read -r hit; do
    file=${hit%%:*}
    rest=${hit#*:}
    line=${rest%%:*}
    target=$(sed -E 's/.*#include "([^/"]+)\/.*/\1/' <<<"$rest")
    [ -n "${allowed[$target]+x}" ] || continue   # not a host folder (e.g. opencv2/...)
    case " ${allowed[$layer]} " in
      *" $target "*) ;;
      *) echo "$file:$line: $layer/ includes $target/ (allowed: ${allowed[$layer]})" >&2; bad=1 ;;
    esac
  done < <(grep -Hn -E '^[[:space:]]*#[[:space:]]*include[[:space:]]+"[^/"]+/' "$dir"*.cpp "$dir"*.hpp 2>/dev/null || true)
  # a bare include ("x.hpp") would bypass the check: every host header is named by its folder
  if grep -Hn -E '^[[:space:]]*#[[:space:]]*include[[:space:]]+"[^/"]+\.hpp"' "$dir"*.cpp "$dir"*.hpp 2>/dev/null; then
    echo "  (host headers are included as \"folder/name.hpp\")" >&2
    bad=1
  fi
done
exit $bad
