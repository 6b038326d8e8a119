#!/bin/sh
# Scripts that set pipefail must not pipe into "grep -q": grep leaves at its first
# match, the producer still writing gets SIGPIPE, and the pipeline fails now and
# then, depending on scheduling (it made every kernel-VM test skip on a busy
# machine). Match against a variable or a here-string instead.
# usage: check_pipefail.sh REPO
cd "$1" || exit 2
bad=0
for f in $(git ls-files '*.sh' .ci/run); do
	grep -q 'pipefail' "$f" || continue
	if grep -n '|[[:space:]]*grep[[:space:]][^|]*-[a-zA-Z]*q' "$f" | grep -v '^[0-9]*:[[:space:]]*#'; then
		echo "$f: a pipe into grep -q under pipefail (see above)" >&2
		bad=1
	fi
done
[ "$bad" = 0 ] && echo "no pipe into grep -q in a pipefail script"
exit "$bad"
