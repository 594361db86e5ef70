#!/usr/bin/env python3
"""Explicit-state solver + arithmetic-law search for the 1-axis quadcopter game.
Standard library only. Usage: python3 law.py [solve|search...]"""
import sys, time, os, itertools
from collections import deque
NS=209*17*5*2
def idx(p,v,kq,st): return ((((p+104)*17+(v+8))*5+(kq+2))<<1)|st
STATES=[(p,v,kq,st) for p in range(-104,105) for v in range(-8,9) for kq in range(-2,3) for st in (0,1)]
INPUTS=[(ev,ep) for ev in (-1,0,1) for ep in range(-2,3)]
INF=10**9

def build():
    """base[i][u] = index of successor with k=-2 (succ for k is base+2*(k+2)); -1 = range violation;
    base[i]=None if the state itself violates settled->|p|<=20."""
    base=[None]*NS
    for i,(p,v,kq,st) in enumerate(STATES):
        if st and abs(p)>20: continue
        st2 = 1 if (st or (abs(p)<=8 and abs(v)<=1 and kq==0)) else 0
        row=[]
        for ev,ep in INPUTS:
            vn=v+kq+ev; pn=p+2*v+kq+ep
            row.append(-1 if (abs(vn)>8 or abs(pn)>104) else idx(pn,vn,-2,st2))
        base[i]=row
    return base

def solve(base):
    KL=[[k for k in range(-2,3) if abs(k-kq)<=3] for kq in range(-2,3)]
    W=[base[i] is not None and -1 not in base[i] for i in range(NS)]
    while True:
        ch=False
        for i in range(NS):
            if not W[i]: continue
            kl=KL[STATES[i][2]+2]
            for b in base[i]:
                if not any(W[b+2*(k+2)] for k in kl): W[i]=False; ch=True; break
        if not ch: break
    rank=[0 if (W[i] and STATES[i][3]) else INF for i in range(NS)]
    j=0
    while True:
        j+=1; new=[]
        for i in range(NS):
            if not W[i] or rank[i]<INF: continue
            kl=KL[STATES[i][2]+2]
            if all(any(W[n] and rank[n]<j for n in (b+2*(k+2) for k in kl)) for b in base[i]): new.append(i)
        if not new: break
        for i in new: rank[i]=j
    return W,rank

BASE=build()
W,RANK=solve(BASE)  # a few seconds
INIT=[i for i,(p,v,kq,st) in enumerate(STATES) if abs(p)<=64 and abs(v)<=1 and not st]
# per-state pair data: (b, pn, vn, st2, ev, ep)
PAIRS=[None]*NS
for i in range(NS):
    if W[i]:
        p,v,kq,st=STATES[i]
        PAIRS[i]=[(BASE[i][u], p+2*v+kq+ep, v+kq+ev, BASE[i][u]&1, ev, ep) for u,(ev,ep) in enumerate(INPUTS)]

def closed_loop(law, early=True, want_cycle=True, maxfail=50):
    """law(p,v,kq,st,ev,ep,pn,vn,st2)->k (already clamped to [-2,2]; rate clamp applied here).
    Returns dict: reach states, pairs, weak fails, strong (permissive) fails, cycle flag."""
    seen=bytearray(NS); stack=list(INIT)
    for i in INIT: seen[i]=1
    pairs=0; wf=0; sf=0; wex=[]; sex=[]; succ={}
    while stack:
        i=stack.pop()
        p,v,kq,st=STATES[i]; r=RANK[i]; lo=kq-3; hi=kq+3
        out=[] if (want_cycle and not st) else None
        for (b,pn,vn,st2,ev,ep) in PAIRS[i]:
            k=law(p,v,kq,st,ev,ep,pn,vn,st2)
            if k<lo: k=lo
            elif k>hi: k=hi
            pairs+=1
            n=b+2*(k+2)
            if not W[n]:
                wf+=1
                if len(wex)<maxfail: wex.append((STATES[i],(ev,ep),k))
                if early: return dict(ok=False,weak_fail=wf,pairs=pairs,reach=sum(seen),wex=wex,strong_fail=sf)
                continue
            if not st and RANK[n]>=r:
                sf+=1
                if len(sex)<maxfail: sex.append((STATES[i],(ev,ep),k,r,RANK[n]))
            if out is not None and not (n&1): out.append(n)
            if not seen[n]: seen[n]=1; stack.append(n)
        if out is not None: succ[i]=out
    cyc=None
    if want_cycle:
        # Kahn on unsettled reachable subgraph
        indeg={i:0 for i in succ}
        for i,o in succ.items():
            for n in o: indeg[n]=indeg.get(n,0)+1
        q=[i for i,d in indeg.items() if d==0]; cnt=0
        while q:
            i=q.pop(); cnt+=1
            for n in succ.get(i,()):
                indeg[n]-=1
                if indeg[n]==0: q.append(n)
        cyc = cnt<len(indeg)
        left=len(indeg)-cnt
    return dict(ok=(wf==0 and not cyc), weak_fail=wf, strong_fail=sf, pairs=pairs, reach=sum(seen),
                cycle=cyc, cyc_states=(left if want_cycle else None), wex=wex, sex=sex)

def clamp2(k): return -2 if k<-2 else (2 if k>2 else k)
def rdiv(N,q,mode):
    if mode==0: return N//q                  # floor
    if mode==1: return (2*N+q)//(2*q)        # round half up
    # mode 2: truncate toward zero
    return N//q if N>=0 else -((-N)//q)

if __name__=='__main__' and len(sys.argv)>1 and sys.argv[1]=='solve':
    nW=sum(W); nA=sum(1 for r in RANK if r<INF)
    print('|W|',nW,'|A|',nA,'init',len(INIT),'init in A',sum(1 for i in INIT if RANK[i]<INF),
          'max rank',max(r for r in RANK if r<INF),'max rank init',max(RANK[i] for i in INIT))

# ---------------------------------------------------------------------------
# Laws.  All take (p,v,kq,st,ev,ep,pn,vn,st2); pn=p+2v+kq+ep, vn=v+kq+ev, st2=settled'.
# Searches over the families are in search1.py .. search7.py (same checker).
def settled_law(pn,vn):            # k = clamp(round_half_up((-pn-6*vn)/8))
    return clamp2(rdiv(-pn-6*vn,8,1))
def greedy_rom(p,v,kq,st,ev,ep,pn,vn,st2, use_kq=True):
    """min-rank successor (ties: 0,-1,1,-2,2). Address (pn,vn,st2[,kq])."""
    b=idx(pn,vn,-2,st2); best=None
    for k in (0,-1,1,-2,2):
        if use_kq and abs(k-kq)>3: continue
        n=b+2*(k+2)
        if W[n] and (best is None or RANK[n]<best[0]): best=(RANK[n],k)
    return best[1] if best else 0
WP,WV=20,3
ROM={(pn,vn):greedy_rom(0,0,0,0,0,0,pn,vn,0,use_kq=False) for pn in range(-WP,WP+1) for vn in range(-WV,WV+1)}
def hybrid(p,v,kq,st,ev,ep,pn,vn,st2):
    if st2: return settled_law(pn,vn)
    if -WP<=pn<=WP and -WV<=vn<=WV: return ROM[(pn,vn)]
    return clamp2(rdiv(-pn-13*vn,13,1))
def hybrid_hw(p,v,kq,st,ev,ep,pn,vn,st2):
    """same law written with constant comparators only (what the FPGA would do)."""
    if st2:
        N=-pn-6*vn
        k= 2 if N>=12 else 1 if N>=4 else -2 if N<=-13 else -1 if N<=-5 else 0
    elif -WP<=pn<=WP and -WV<=vn<=WV: k=ROM[(pn,vn)]
    else:
        N=-pn-13*vn
        k= 2 if N>=20 else 1 if N>=7 else -2 if N<=-20 else -1 if N<=-7 else 0
    if kq==2 and k==-2: k=-1
    if kq==-2 and k==2: k=1
    return k
def near_miss(p,v,kq,st,ev,ep,pn,vn,st2):
    if st2: return settled_law(pn,vn)
    if -8<=pn<=8 and -1<=vn<=1: return 0
    return clamp2(rdiv(-pn-13*vn,12,1))

def show(name,r): print('%-34s'%name,{k:r[k] for k in r if k not in('wex','sex')})
if __name__=='__main__' and len(sys.argv)>1 and sys.argv[1]=='verify':
    show('greedy ROM (pn,vn,st2,kq)',closed_loop(greedy_rom,early=False))
    show('greedy ROM (pn,vn,st2) no kq',closed_loop(lambda *a:greedy_rom(*a,use_kq=False),early=False))
    show('hybrid (settled lin/ROM/lin)',closed_loop(hybrid,early=False))
    show('hybrid_hw',closed_loop(hybrid_hw,early=False))
    show('near miss: pure arithmetic',closed_loop(near_miss,early=False))
    # equality of hybrid and hybrid_hw on all W pairs
    diff=0
    for i in range(NS):
        if W[i]:
            p,v,kq,st=STATES[i]
            for (b,pn,vn,st2,ev,ep) in PAIRS[i]:
                a1=max(kq-3,min(kq+3,hybrid(p,v,kq,st,ev,ep,pn,vn,st2)))
                if a1!=hybrid_hw(p,v,kq,st,ev,ep,pn,vn,st2): diff+=1
    print('hybrid vs hybrid_hw mismatches on all W pairs:',diff)
    print('ROM |pn|<=%d,|vn|<=%d, rows vn=-%d..%d, cols pn=-%d..%d (digits k+2):'%(WP,WV,WV,WV,WP,WP))
    for vn in range(-WV,WV+1): print('  vn=%+d '%vn+''.join(str(ROM[(pn,vn)]+2) for pn in range(-WP,WP+1)))
