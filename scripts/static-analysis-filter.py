#!/usr/bin/env python3
"""Compares a clang-tidy or cppcheck log with the baseline (scripts/static-analysis.baseline).

Usage: static-analysis-filter.py TOOL LOG BASELINE REPO_TOP TOOL_EXIT_CODE

Every finding in LOG (`file:line:col: warning|error: message [check]`) must match a baseline entry
of the same tool: same check, same file, and the entry's text occurring in the message. Findings
are not matched by line number, so an entry survives edits elsewhere in its file. Exits 1 when a
finding matches no entry, or when the tool failed without reporting a finding (a crash, a file it
could not parse). Entries that match nothing are listed as stale (fixed: delete them), not fatal,
so that applying a pending patch keeps CI green.
"""
import re
import sys

ANSI = re.compile(r'\x1b\[[0-9;]*m')  # run-clang-tidy colours its output
FINDING = re.compile(r'^(?P<file>[^\s:][^:]*):(?P<line>\d+):(?P<col>\d+): (?P<sev>warning|error): '
                     r'(?P<msg>.*?) \[(?P<check>[^\]]+)\]$')


def load_baseline(path, tool):
    entries = []
    with open(path, encoding='utf-8') as f:
        for n, raw in enumerate(f, 1):
            line = raw.strip()
            if not line or line.startswith('#'):
                continue
            fields = [x.strip() for x in line.split('|')]
            if len(fields) != 5 or not all(fields):
                sys.exit(f'{path}:{n}: want "tool | check | path | message text | reason"')
            if fields[0] == tool:
                entries.append({'where': f'{path}:{n}', 'check': fields[1], 'path': fields[2],
                                'text': fields[3], 'reason': fields[4], 'hits': 0})
    return entries


def main():
    tool, log, baseline, top, tool_rc = sys.argv[1:6]
    top = top.rstrip('/') + '/'
    entries = load_baseline(baseline, tool)
    findings = {}
    with open(log, encoding='utf-8', errors='replace') as f:
        for raw in f:
            m = FINDING.match(ANSI.sub('', raw.rstrip('\n')))
            if not m:
                continue
            path = m['file'][len(top):] if m['file'].startswith(top) else m['file']
            # clang-tidy: "[bugprone-foo,-warnings-as-errors]"
            check = [c for c in m['check'].split(',') if c != '-warnings-as-errors'][0]
            key = (path, int(m['line']), int(m['col']), check)
            findings.setdefault(key, m['msg'])  # a header's finding repeats per translation unit

    unexplained = []
    for (path, line, col, check), msg in sorted(findings.items()):
        match = next((e for e in entries if e['check'] == check and e['path'] == path
                      and e['text'] in msg), None)
        if match is None:
            unexplained.append(f'  {path}:{line}:{col}: {msg} [{check}]')
        else:
            match['hits'] += 1
            print(f'  baseline: {path}:{line}: [{check}] {match["reason"]}')
    for e in entries:
        if e['hits'] == 0:
            print(f'  stale baseline entry ({e["where"]}: {e["check"]} in {e["path"]}): '
                  f'no such finding any more; delete the entry')
    explained = len(findings) - len(unexplained)
    if unexplained:
        print(f'{tool}: {len(unexplained)} finding(s) not in the baseline:')
        print('\n'.join(unexplained))
        print(f'{tool}: fix them, or add each to {baseline} with the reason it is accepted')
        return 1
    if tool_rc != '0' and not findings:
        print(f'{tool}: failed (exit {tool_rc}) without a finding; see {log}')
        return 1
    print(f'{tool}: no unexplained findings ({explained} in the baseline)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
