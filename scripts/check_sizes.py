#!/usr/bin/env python3
"""The size rule of docs/architecture.md, checked by ctest (code.sizes) and so by CI.

  scripts/check_sizes.py [ROOT ...]      (default: gvio)

Prints, and exits 1 for: a source file (.cpp .hpp .h .cc .inc) over MAX_FILE lines, a
function over MAX_FUNC lines (signature line to closing brace; lambdas count with the
function that holds them), and a production source under gvio/ or apps/ that includes the
test-support headers (testing/gvio_testing/). Function bodies are found by brace matching on
the source with comments and string literals blanked, at namespace or class scope.
"""
import re, sys, os

MAX_FILE = 600
MAX_FUNC = 80

def strip(text):
    # remove comments, string and char literals (keep newlines)
    out = []
    i, n = 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            i = n if j < 0 else j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append('\n' * text.count('\n', i, j))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            if m:
                end = ')' + m.group(1) + '"'
                j = text.find(end, i)
                j = n if j < 0 else j + len(end)
                out.append('""' + '\n' * text.count('\n', i, j))
                i = j
            else:
                out.append(c); i += 1
        elif c == '"' or (c == "'" and not (i > 0 and text[i-1].isalnum())):
            q = c; j = i + 1
            while j < n and text[j] != q:
                j += 2 if text[j] == '\\' else 1
            out.append(q + q)
            i = j + 1
        else:
            out.append(c); i += 1
    return ''.join(out)

def functions(text):
    s = strip(text)
    stack = []  # kinds: 'scope' (namespace/class/extern) or 'func' or 'block'
    res = []
    line = 1
    last = 0  # index after last ; { or }
    for i, c in enumerate(s):
        if c == '\n':
            line += 1
        elif c == '{':
            head = s[last:i]
            kind = 'block'
            if all(k[0] == 'scope' for k in stack):
                h = ' '.join(head.split())
                if re.search(r'\b(namespace|class|struct|union|enum)\b[^()]*$', h) or re.search(r'extern\s+""\s*$', h):
                    kind = 'scope'
                elif ')' in h or re.search(r'\boperator\b', h):
                    kind = 'func'
                    name = re.findall(r'([~\w:]+(?:operator\S*)?)\s*\(', h)
                    stack.append(('func', line, name[0] if name else h[-40:]))
                    last = i + 1
                    continue
                elif '=' in h:
                    kind = 'block'
            stack.append((kind, line, None))
            last = i + 1
        elif c == '}':
            if stack:
                kind, start, name = stack.pop()
                if kind == 'func':
                    res.append((name, start, line, line - start + 1))
            last = i + 1
        elif c == ';':
            last = i + 1
    return res

def main(argv):
    roots = argv[1:] or ['gvio']
    bad = 0
    for root in roots:
        for dp, _, fns in os.walk(root):
            for f in sorted(fns):
                if not f.endswith(('.cpp', '.hpp', '.h', '.cc', '.inc')):
                    continue
                p = os.path.join(dp, f)
                text = open(p, encoding='utf-8', errors='replace').read()
                nl = text.count('\n')
                if nl > MAX_FILE:
                    print(f'{p}: {nl} lines (max {MAX_FILE})'); bad += 1
                for name, a, b, ln in functions(text):
                    if ln > MAX_FUNC:
                        print(f'{p}:{a}: function {name} is {ln} lines (max {MAX_FUNC})'); bad += 1
    here = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    for prod in ('gvio', 'apps'):
        for dp, _, fns in os.walk(os.path.join(here, prod)):
            for f in sorted(fns):
                if f.endswith(('.cpp', '.hpp', '.inc')) and not f.endswith('_test.cpp'):
                    p = os.path.join(dp, f)
                    if '"gvio_testing/' in open(p, encoding='utf-8', errors='replace').read():
                        print(f'{os.path.relpath(p, here)}: includes test support (gvio_testing/) '
                              'outside a test'); bad += 1
    return 1 if bad else 0

if __name__ == '__main__':
    sys.exit(main(sys.argv))
