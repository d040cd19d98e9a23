#!/usr/bin/python3
"""Fills the generated blocks of the documents from the files the main job writes, and checks
that every file a document cites exists.

usage: scripts/docs.py          rewrite the blocks of README.md and docs/*.md
       scripts/docs.py --check  change nothing; exit 1 naming each block that differs from its
                                file and each cited file that does not exist

A block is the text between

    <!-- generated from tables/comparison.md -->
    ...
    <!-- end generated -->

and is that file's content, byte for byte. Numbers the documents show live only in such
blocks, so that they cannot go stale: the main job (scripts/reproduce.sh) rewrites
tables/ and then this script rewrites the blocks.
"""
import os
import re
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from outfile import write_text  # noqa: E402

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLOCK = re.compile(
    r"(<!-- generated from (?P<file>[^ ]+) -->\n)(?P<body>.*?)(<!-- end generated -->)",
    re.S,
)
# Paths a document cites: markdown links, and `code` spans that name a file of the checkout.
LINK = re.compile(r"\]\((?P<path>[^)#\s]+)(#[^)]*)?\)")
CODE = re.compile(r"`(?P<path>(?:figures|tables|docs|scripts|studies|models|profiles|src|tests|examples|python|\.ci)/[^`\s]*)`")
# Spans that are patterns or placeholders, not one file.
PATTERN = re.compile(r"[*{}<>\[\]]|\b[A-Z]{3,}\b|\.\.\.")


def documents():
    out = [os.path.join(ROOT, "README.md")]
    docs = os.path.join(ROOT, "docs")
    if os.path.isdir(docs):
        out += sorted(os.path.join(docs, f) for f in os.listdir(docs) if f.endswith(".md"))
    return out


def fill(text, doc):
    """The document with each block replaced by its file; the files that are missing."""
    missing = []

    def replace(m):
        path = os.path.join(ROOT, m.group("file"))
        if not os.path.isfile(path):
            missing.append(m.group("file"))
            return m.group(0)
        with open(path, encoding="utf-8") as f:
            body = f.read()
        if body and not body.endswith("\n"):
            body += "\n"
        return m.group(1) + body + m.group(4)

    return BLOCK.sub(replace, text), missing


def cited(text, doc):
    """Paths the document cites that do not exist (relative to the document for links,
    to the checkout for code spans)."""
    bad = []
    here = os.path.dirname(doc)
    for m in LINK.finditer(text):
        p = m.group("path")
        if "://" in p or p.startswith("mailto:") or PATTERN.search(p):
            continue
        if not os.path.exists(os.path.normpath(os.path.join(here, p))):
            bad.append(p)
    for m in CODE.finditer(text):
        p = m.group("path").rstrip(".,:;")
        if PATTERN.search(p):
            continue
        if not os.path.exists(os.path.join(ROOT, p)):
            bad.append(p)
    return bad


def main():
    check = sys.argv[1:] == ["--check"]
    if sys.argv[1:] not in ([], ["--check"]):
        sys.exit(__doc__)
    problems = []
    for doc in documents():
        with open(doc, encoding="utf-8") as f:
            text = f.read()
        new, missing = fill(text, doc)
        rel = os.path.relpath(doc, ROOT)
        for m in missing:
            problems.append(f"{rel}: a block is generated from {m}, which does not exist (run scripts/reproduce.sh)")
        for p in cited(text, doc):
            problems.append(f"{rel}: cites {p}, which is not in the checkout")
        if new != text:
            if check:
                stale = [m.group("file") for m in BLOCK.finditer(text)
                         if m.group(0) not in new]
                problems.append(f"{rel}: generated blocks differ from their files ({', '.join(stale)}); run scripts/docs.py")
            else:
                write_text(doc, new)
    for p in problems:
        print(f"docs: {p}", file=sys.stderr)
    if problems:
        sys.exit(1)


if __name__ == "__main__":
    main()
