#!/usr/bin/env bash
# Installs kubernetes-models (the Kubernetes OpenAPI schemas as JSON-schema validators) and
# js-yaml, pinned, into tools/k8s-validator/, for tests/deploy/validate_k8s.js
# (scripts/install-npm-tool.sh: idempotent; exit 77 when node or a package cannot be fetched).
exec "$(dirname "$0")/install-npm-tool.sh" k8s-validator kubernetes-models@4.5.1 js-yaml@4.1.0
