#!/usr/bin/env bash
# The project's IDL through fastddsgen (eProsima's generator for Fast DDS, Debian's package): a
# strict OMG IDL parser, unlike Cyclone's idlc. It must generate the types without an error;
# its warnings about @topic (a Cyclone annotation it ignores, which changes nothing on the wire)
# are expected. Usage: fastddsgen_check.sh FILE.idl. Exit 0 ok, 1 rejected, 77 fastddsgen absent.
set -uo pipefail
idl="${1:?usage: fastddsgen_check.sh FILE.idl}"
if ! command -v fastddsgen > /dev/null 2>&1; then
  echo "SKIP: fastddsgen not installed (apt-get install fastddsgen; ./quadsmc test installs it)"
  exit 77
fi
out="$(mktemp -d)"
trap 'rm -rf "$out"' EXIT
cp "$idl" "$out/"
name="$(basename "$idl" .idl)"
log="$(cd "$out" && fastddsgen -replace "$(basename "$idl")" 2>&1)"
rc=$?
echo "$log"
if [ "$rc" -ne 0 ] || echo "$log" | grep -qi 'error' || [ ! -s "$out/$name.h" ]; then
  echo "fastddsgen rejects $idl (exit $rc)"
  exit 1
fi
unexpected="$(echo "$log" | grep WARNING | grep -v 'Annotation topic not supported' || true)"
if [ -n "$unexpected" ]; then
  echo "fastddsgen warns beyond the ignored @topic:"
  echo "$unexpected"
  exit 1
fi
echo "fastddsgen generated $name.h, $name.cxx and the PubSub types from $idl"
