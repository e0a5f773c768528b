#!/usr/bin/env python3
"""Checks the relative links and images of the repository's Markdown files.

Scans every *.md file under the repository root (skipping any folder named target,
vendor, runs, .git, node_modules, venv, .venv, build or __pycache__, and *.egg-info)
for inline links `[text](path)` and images `![alt](path)`, and prints, as
`file:line: target`, every one whose relative path names no existing file or folder.
Links to http:, https:, mailto: (or any other scheme) and pure `#anchor` links are
ignored; a `#anchor` suffix is stripped before the path is checked (anchors themselves
are not checked).
Paths are resolved against the Markdown file's own folder (a leading `/` against the
repository root). Links inside fenced code blocks (``` or ~~~) and inline code spans
are ignored.

Exits 0 when every link resolves, 1 when any does not.
Usage: python3 deploy/bench/check_links.py [repository root, default: this script's ../..]"""
import os
import re
import sys
from urllib.parse import unquote

SKIP_DIRS = {"target", "vendor", "runs", ".git", "node_modules", "venv", ".venv", "build",
             "__pycache__"}
# [text](target) or ![alt](target), target up to the first space (a title may follow) or ')'.
# The text may hold one level of brackets (e.g. an image inside a link).
LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]+)>?(?:\s+[\"'(][^)]*)?\)")
SCHEME = re.compile(r"^[A-Za-z][A-Za-z0-9+.-]*:")
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1")


def markdown_files(root):
    for d, dirs, files in os.walk(root):
        dirs[:] = sorted(x for x in dirs if x not in SKIP_DIRS and not x.endswith(".egg-info"))
        for f in sorted(files):
            if f.endswith(".md"):
                yield os.path.join(d, f)


def broken_links(root, path):
    fence = None
    for n, line in enumerate(open(path, encoding="utf-8", errors="replace"), 1):
        s = line.lstrip()
        if fence:
            if s.startswith(fence):
                fence = None
            continue
        if s.startswith("```") or s.startswith("~~~"):
            fence = s[:3]
            continue
        for m in LINK.finditer(CODE_SPAN.sub("", line)):
            target = m.group(1)
            if target.startswith("#") or SCHEME.match(target):
                continue
            target = unquote(target.split("#", 1)[0].split("?", 1)[0])
            if not target:
                continue
            base = root if target.startswith("/") else os.path.dirname(path)
            if not os.path.exists(os.path.join(base, target.lstrip("/"))):
                yield n, m.group(1)


def main():
    here = os.path.dirname(os.path.abspath(__file__))
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else os.path.join(here, "..", ".."))
    bad = 0
    files = 0
    for path in markdown_files(root):
        files += 1
        for n, target in broken_links(root, path):
            print(f"{os.path.relpath(path, root)}:{n}: {target}")
            bad += 1
    print(f"{files} Markdown files, {bad} broken link(s)", file=sys.stderr)
    sys.exit(1 if bad else 0)


if __name__ == "__main__":
    main()
