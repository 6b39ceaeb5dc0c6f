#!/usr/bin/env python3
"""The code's shape, as the brief asks it: no line over 100 characters in src/ and www/, no
Rust function in src/ over 80 lines. Prints each offence and the counts; exits 1 when there
is any, or with `--at-most LINES FUNCTIONS` (the test command's ratchet while the old
offences are being paid off) when there are more than that. `--report`: the counts only."""
import pathlib
import re
import sys

MAX_LINE, MAX_FN = 100, 80
root = pathlib.Path(__file__).resolve().parent.parent
FN = re.compile(r'^\s*(pub(\([a-z]+\))?\s+)?(const\s+)?(async\s+)?(unsafe\s+)?fn\s+(\w+)')


def functions(path):
    """(name, first line, length) of every fn with a body, by brace matching (strings and
    comments are rare enough in signatures not to matter; braces inside them are balanced
    in this code base)."""
    lines = path.read_text().split('\n')
    out = []
    for i, line in enumerate(lines):
        m = FN.match(line)
        if not m:
            continue
        depth, opened = 0, False
        for j in range(i, len(lines)):
            code = re.sub(r'//.*', '', re.sub(r"'.'|\"(\\.|[^\"\\])*\"", '""', lines[j]))
            depth += code.count('{') - code.count('}')
            opened = opened or '{' in code
            if opened and depth <= 0:
                out.append((m.group(6), i + 1, j - i + 1))
                break
            if not opened and code.rstrip().endswith(';'):
                break
    return out


def main():
    report = '--report' in sys.argv
    long_lines, long_fns = [], []
    for path in sorted(root.glob('src/**/*.rs')) + sorted(root.glob('www/*.*')):
        if path.suffix not in ('.rs', '.js', '.html', '.css', '.wgsl', '.mjs'):
            continue
        rel = path.relative_to(root)
        for n, line in enumerate(path.read_text().split('\n'), 1):
            if len(line) > MAX_LINE:
                long_lines.append(f'{rel}:{n}: {len(line)} characters')
        if path.suffix == '.rs':
            for name, start, length in functions(path):
                if length > MAX_FN:
                    long_fns.append(f'{rel}:{start}: fn {name} is {length} lines')
    if not report:
        print('\n'.join(long_lines + long_fns))
    print(f'[shape] {len(long_lines)} lines over {MAX_LINE} characters, '
          f'{len(long_fns)} functions over {MAX_FN} lines')
    if '--at-most' in sys.argv:
        k = sys.argv.index('--at-most')
        lines_max, fns_max = int(sys.argv[k + 1]), int(sys.argv[k + 2])
        worse = len(long_lines) > lines_max or len(long_fns) > fns_max
        if worse:
            print(f'[shape] more than the {lines_max} long lines / {fns_max} long functions '
                  'allowed: shorten the new ones')
        return 1 if worse else 0
    return 1 if (long_lines or long_fns) else 0


if __name__ == '__main__':
    sys.exit(main())
