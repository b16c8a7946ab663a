"""The AIML reference: python-aiml 0.9.3 replaying an inputs file as a transcript.

    python aiml_transcript.py --aiml DIR [--bot-file FILE] INPUTS > expected.txt

The transcript format is `adverb aiml transcript`'s (docs/dialogue.md): `#` lines copied (and
`#@session NAME` starts a fresh session), blank lines kept, each input as `> input` then
`< response` (a bare `<` when empty; newlines as `\\n`). Files are learned in sorted path order,
as adverb loads them, with the working folder set to DIR so `<learn>` paths mean the same.
`<random>` uses Python's generator (`--seed`, default 1); compare random answers with `#@nocompare`.
"""

import argparse
import contextlib
import glob
import io
import os
import random
import sys

import aiml


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--aiml", required=True)
    p.add_argument("--bot-file")
    p.add_argument("--seed", type=int, default=1, help="seed of <random> (Python's generator)")
    p.add_argument("inputs")
    a = p.parse_args()
    inputs = open(a.inputs, encoding="utf-8").read().splitlines()
    random.seed(a.seed)
    kernel = aiml.Kernel()
    kernel.verbose(False)
    if a.bot_file:
        for line in open(a.bot_file, encoding="utf-8"):
            line = line.strip()
            if line and not line.startswith("#") and "=" in line:
                key, value = line.split("=", 1)
                kernel.setBotPredicate(key.strip(), value.strip())
    root = os.path.abspath(a.aiml)
    os.chdir(root)
    for f in sorted(glob.glob(os.path.join(root, "**", "*.aiml"), recursive=True)):
        # python-aiml prints its progress to stdout; keep the transcript clean.
        with contextlib.redirect_stdout(io.StringIO()):
            kernel.learn(f)
    session = "default"
    out = []
    for line in inputs:
        if line.startswith("#"):
            if line.startswith("#@session"):
                session = line[len("#@session"):].strip()
            out.append(line)
            continue
        if not line.strip():
            out.append("")
            continue
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            reply = kernel.respond(line, session)
        reply = reply.replace("\n", "\\n")
        out.append("> " + line)
        out.append("< " + reply if reply else "<")
    sys.stdout.write("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
