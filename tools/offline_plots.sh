#!/usr/bin/env bash
# `make plots`: DVC's plots page (dvc plots show) that works without internet. DVC's page
# loads vega, vega-lite and vega-embed from a CDN; here the same versions come from the npm
# registry once (into .dvc/tmp/vega, not committed) and go inline into an HTML template.
set -euo pipefail
dir=.dvc/tmp/vega
template=$dir/offline_plots.html
mkdir -p "$dir"
if [ ! -s "$template" ]; then
  for pkg in vega@5.20.2 vega-lite@5.2.0 vega-embed@6.18.2; do  # the versions dvc-render 1.0.2 asks the CDN for
    name=${pkg%@*}
    if [ ! -s "$dir/$name.min.js" ]; then
      tarball=$(cd "$dir" && npm pack --silent "$pkg")
      tar -xzf "$dir/$tarball" -C "$dir" "package/build/$name.min.js"
      mv "$dir/package/build/$name.min.js" "$dir/$name.min.js"
      rm -rf "$dir/package" "$dir/$tarball"
    fi
  done
  {
    printf '<!DOCTYPE html>\n<html>\n<head>\n<meta charset="utf-8">\n<title>dpmpbkit: DVC plots</title>\n'
    for name in vega vega-lite vega-embed; do
      printf '<script>\n'; cat "$dir/$name.min.js"; printf '\n</script>\n'
    done
    printf '</head>\n<body>\n{plot_divs}\n</body>\n</html>\n'
  } > "$template.tmp"
  mv "$template.tmp" "$template"
fi
dvc plots show --html-template "$template" -o dvc_plots "$@"
