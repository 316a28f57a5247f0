#!/usr/bin/python3
"""The README's synopsis lines against `airbrake CMD --help`, and the help
against what the parser takes.

Every line of a ```sh block of README.md that starts with `airbrake CMD`
names options; each of them must appear in the help text of that
subcommand (`airbrake dbc show ...` is checked against `airbrake dbc --help`),
and `airbrake --help` must list every subcommand the README shows. Lines
with `...` continue the previous command's options. Every subcommand of
`airbrake --help` must have a synopsis line in the README.

The help is generated from the subcommand's option table (tools/cli.h), and
so is what it accepts: every option the help shows with a value
(`  --dt S   ...`) is given without one, and must be refused as needing a
value, not as unknown.

Usage: help_vs_readme.py AIRBRAKE README.md [sanitized]
("sanitized": the ASan build, ~10x slower to start: the per-option check
only for the first value option of each subcommand.)
"""
import re
import subprocess
import sys


def main():
    airbrake, readme = sys.argv[1], sys.argv[2]
    sanitized = len(sys.argv) > 3 and sys.argv[3] == "sanitized"
    text = open(readme).read()
    blocks = re.findall(r"```sh\n(.*?)```", text, re.S)
    lines = []
    prev = None
    for b in blocks:
        for raw in b.splitlines():
            line = raw.split("#")[0].rstrip()
            m = re.match(r"\s*airbrake\s+([a-z]+)", line)
            if m:
                prev = m.group(1)
                lines.append((prev, line))
            elif prev and re.match(r"\s+\[?--", line):  # continuation line
                lines.append((prev, line))
    if not lines:
        sys.exit("help_vs_readme: no synopsis lines found in %s" % readme)
    top = subprocess.run([airbrake, "--help"], capture_output=True, text=True).stdout
    problems, checked = [], 0
    helps = {}
    for cmd, line in lines:
        if cmd not in helps:
            p = subprocess.run([airbrake, cmd, "--help"], capture_output=True, text=True)
            helps[cmd] = p.stdout + p.stderr if p.returncode == 0 else None
            if p.returncode != 0:
                problems.append("airbrake %s --help: exit %d" % (cmd, p.returncode))
            if not re.search(r"^\s+%s\s" % re.escape(cmd), top, re.M):
                problems.append("airbrake --help does not list '%s'" % cmd)
        h = helps[cmd]
        if h is None:
            continue
        for opt in sorted(set(re.findall(r"(--[a-z][a-z0-9-]*)", line))):
            checked += 1
            if not re.search(r"(?<![a-z0-9-])%s(?![a-z0-9-])" % re.escape(opt), h):
                problems.append("README: `%s` has %s, `airbrake %s --help` does not" % (line.strip()[:70], opt, cmd))
    listed = re.findall(r"^  ([a-z]+) ", top, re.M)
    for cmd in listed:
        if cmd not in helps:
            problems.append("README has no synopsis line of `airbrake %s` (listed by airbrake --help)" % cmd)
    # every option with a value in a subcommand's help is one its parser takes
    refused = 0
    for cmd in listed:
        p = subprocess.run([airbrake, cmd, "--help"], capture_output=True, text=True)
        # dbc: the options are those of `dbc decode FILE LOG` (and show's --strict, a flag)
        pre = ["decode", "x.dbc", "x.log"] if cmd == "dbc" else []
        refused_here = False
        for opt, val in re.findall(r"^  (--[a-z][a-z0-9-]*)(?: (\S+))?(?:\s{2,}|\n|$)", p.stdout, re.M):
            if not val or (sanitized and refused_here):   # flags run the job
                continue
            refused_here = True
            refused += 1
            r = subprocess.run([airbrake, cmd] + pre + [opt], capture_output=True, text=True)
            if r.returncode != 2 or "%s needs a value" % opt not in r.stderr:
                problems.append("airbrake %s --help shows `%s %s`, but `airbrake %s %s` says (exit %d): %s"
                                % (cmd, opt, val, cmd, opt, r.returncode, r.stderr.strip()[:120]))
        r = subprocess.run([airbrake, cmd] + pre + ["--no-such-option"], capture_output=True, text=True)
        if r.returncode != 2 or "unknown option '--no-such-option'" not in r.stderr:
            problems.append("airbrake %s --no-such-option: exit %d, %s" % (cmd, r.returncode, r.stderr.strip()[:120]))
    print("help_vs_readme: %d synopsis lines, %d subcommands, %d options checked, %d help options refused without "
          "their value" % (len(lines), len(helps), checked, refused))
    for p in problems:
        print("MISMATCH", p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
