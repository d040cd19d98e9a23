#!/usr/bin/python3
# Module import graph of each crate of the workspace, control/src/ (the controller's crate) and
# src/ (the co-simulation's): file-level, from `use crate::a::b`, `super::x`, `crate::a::b::`
# paths; prints every cycle between the modules of a crate. A cycle between the crates cannot
# be: Cargo refuses one.
import os, re, sys
sys.setrecursionlimit(10000)


def cycles(root):
    mods = {}
    for dp, _, fs in os.walk(root):
        for f in fs:
            if f.endswith('.rs'):
                p = os.path.join(dp, f)
                rel = os.path.relpath(p, root)[:-3].replace(os.sep, '::')
                rel = rel.replace('::mod', '') if rel.endswith('::mod') else rel
                if rel in ('lib', 'main'):
                    continue
                mods[rel] = open(p).read()
    names = set(mods)

    def resolve(cur, path):
        parts = path.split('::')
        if parts[0] == 'crate':
            base = []
            parts = parts[1:]
        elif parts[0] == 'super':
            base = cur.split('::')[:-1]
            while parts and parts[0] == 'super':
                parts = parts[1:]
                base = base[:-1] if parts and parts[0] == 'super' else base
        else:
            return None
        cand = base + parts
        while cand:
            n = '::'.join(cand)
            if n in names:
                return n
            cand = cand[:-1]
        return None

    edges = {m: set() for m in mods}
    for m, t in mods.items():
        t = re.sub(r'#\[cfg\(test\)\]\s*mod tests\s*\{.*', '', t, flags=re.S)
        t = '\n'.join(l for l in t.split('\n') if not l.strip().startswith('//'))
        for path in re.findall(r'\b((?:crate|super)(?:::\w+)+)', t):
            r = resolve(m, path)
            if r and r != m and not r.startswith(m + '::') and not m.startswith(r + '::'):
                edges[m].add(r)
    # cycles via SCC
    idx, low, st, on, out, c = {}, {}, [], set(), [], [0]

    def sc(v):
        idx[v] = low[v] = c[0]
        c[0] += 1
        st.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in idx:
                sc(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], idx[w])
        if low[v] == idx[v]:
            comp = []
            while True:
                w = st.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))

    for v in mods:
        if v not in idx:
            sc(v)
    return out, edges


total = 0
for root in ('control/src', 'src'):
    out, edges = cycles(root)
    for comp in out:
        print(f'cycle in {root}/:', comp)
        for a in comp:
            print('   ', a, '->', sorted(e for e in edges[a] if e in comp))
    total += len(out)
print(total, 'cycles')
