#!/usr/bin/env bash
# Installs the Khronos glTF-Validator (the npm package gltf-validator, pinned) into
# tools/gltf-validator/, for the export tests (scripts/install-npm-tool.sh: idempotent; exit 77
# when node or the package cannot be fetched).
exec "$(dirname "$0")/install-npm-tool.sh" gltf-validator gltf-validator@2.0.0-dev.3.10
