#!/usr/bin/env python3
# Lists Rust functions longer than N lines (brace matching, strings and // comments skipped):
#   python3 tools/fnlen.py src 80
import re,sys,glob
res=[]
for f in glob.glob(sys.argv[1]+'/**/*.rs',recursive=True):
    lines=open(f).read().split('\n')
    i=0
    while i<len(lines):
        m=re.match(r'^(\s*)(pub(\([^)]*\))?\s+)?(const\s+)?(unsafe\s+)?(extern "C"\s+)?fn\s+(\w+)',lines[i])
        if m:
            ind=len(m.group(1)); name=m.group(7)
            # find opening brace then matching
            depth=0; started=False; j=i
            while j<len(lines):
                l=re.sub(r'"(\\.|[^"\\])*"','""',lines[j]); l=re.sub(r"//.*","",l)
                for ch in l:
                    if ch=='{': depth+=1; started=True
                    elif ch=='}': depth-=1
                if started and depth==0: break
                if not started and l.rstrip().endswith(';'): break
                j+=1
            n=j-i+1
            if n>int(sys.argv[2]): res.append((n,f,i+1,name))
            i+=1
        else: i+=1
for r in sorted(res,reverse=True): print(*r)
