#!/usr/bin/env bash
# Installs the independent MCAP reader's npm packages (package.json, package-lock.json: exact
# versions) into DIR/node_modules, for tests/recording's RecordingNpm cases. Without a reachable
# npm registry it installs nothing and exits 0: those cases then skip, saying why.
#   install.sh DIR
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
dir=${1:?usage: install.sh DIR}
mkdir -p "$dir"
cp "$here/package.json" "$here/package-lock.json" "$here/read_mcap.mjs" "$dir/"
if [[ -d "$dir/node_modules/@mcap/core" ]] && cmp -s "$here/package-lock.json" "$dir/.installed-lock"; then
  echo "install.sh: packages already installed in $dir"; exit 0
fi
if ! command -v npm > /dev/null; then
  echo "install.sh: npm not found: the independent-reader tests will skip"; exit 0
fi
if ! timeout 60 npm ping > /dev/null 2>&1; then
  echo "install.sh: the npm registry is unreachable: the independent-reader tests will skip"; exit 0
fi
cd "$dir"
rm -rf node_modules
timeout 300 npm ci --no-audit --no-fund --ignore-scripts
cp package-lock.json .installed-lock
echo "install.sh: installed $(ls node_modules/@mcap node_modules/@foxglove | grep -vc :) packages in $dir"
