#!/usr/bin/env bash
# Holds the library's includes to the module map of docs/architecture.md:
#   tools/check_module_map.sh
# Each row of the map's table names a module and the modules it may include
# (and, through them, what they may include). An `#include "obsfm/M/..."`
# in a non-test file of src/obsfm/X/ must have M = X or M allowed for X; no
# file of src/ but exe/obsfm.cc includes host/; every module folder is in
# the table. Prints each breach as FILE:LINE and exits 1 when there is one.
set -euo pipefail
cd "$(dirname "$0")/.."

map=docs/architecture.md
rows=$(awk '/^## Module map/ { on = 1; next } /^## / { on = 0 }
            on && /^\| `[a-z]+` \|/' "$map")
if [[ -z "$rows" ]]; then
  echo "$map: no module table under '## Module map'" >&2
  exit 1
fi

# "module allowed..." a line: the closure of each row's modules.
allowed=$(awk -F'|' '
  {
    name = $2; gsub(/[ `]/, "", name)
    order[++n] = name; known[name] = 1; deps[name] = $4
  }
  END {
    for (i = 1; i <= n; ++i) {
      m = order[i]; text = deps[m]
      if (text ~ /all of the above/)
        for (j = 1; j < i; ++j) direct[m, order[j]] = 1
      count = split(text, words, /[^a-z]+/)
      for (k = 1; k <= count; ++k)
        if (words[k] in known) direct[m, words[k]] = 1
    }
    for (i = 1; i <= n; ++i) {            # the closure, in table order
      m = order[i]; line = m
      for (changed = 1; changed;) {
        changed = 0
        for (j = 1; j <= n; ++j) {
          a = order[j]
          if (!((m, a) in direct) || (m, a) in closed) continue
          closed[m, a] = 1; changed = 1; line = line " " a
          for (k = 1; k <= n; ++k)
            if ((a, order[k]) in direct) direct[m, order[k]] = 1
        }
      }
      print line
    }
  }' <<<"$rows")

failed=0
for folder in src/obsfm/*/; do
  module=$(basename "$folder")
  if ! grep -q "^$module\b" <<<"$allowed"; then
    echo "$folder: module not in the map of $map" >&2
    failed=1
  fi
done

while IFS=: read -r file line include; do
  module=${file#src/obsfm/}; module=${module%%/*}
  target=${include#*\"obsfm/}; target=${target%%/*}
  [[ "$target" == "$module" ]] && continue
  if ! grep -qE "^$module( .*)? $target( |\$)" <<<"$allowed"; then
    echo "$file:$line: $module may not include $target ($map)" >&2
    failed=1
  fi
done < <(grep -rnE '^#include "obsfm/[a-z_]+/' src/obsfm \
           --include='*.h' --include='*.cc' | grep -v '_test\.cc:' || true)

while IFS=: read -r file line _; do
  [[ "$file" == src/obsfm/exe/obsfm.cc ]] && continue
  echo "$file:$line: the library never includes host/ ($map)" >&2
  failed=1
done < <(grep -rnE '^#include "host/' src --include='*.h' --include='*.cc' || true)

if [[ $failed -eq 0 ]]; then
  echo "module map: $(wc -l <<<"$allowed") modules, every include allowed"
fi
exit $failed
