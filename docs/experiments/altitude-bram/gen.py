#!/usr/bin/env python3
"""Generate BRAM implementations of the greedy ROM controller (law.py) for iCE40 HX8K.
usage: python3 gen.py VARIANT OUTDIR [NCYCLES [SEED]]  -> OUTDIR/top.v, rom_B_S.hex, tb.v, vec.txt
Memory: words of 16 bits (15 used: k for kq=-2..2, 3 bits each, slot j=kq+2 at bits [3j+2:3j]),
stored as 2048x2 SB_RAM40_4K slices (8 slices per bank; bank = address bits above bit 10).
kq = word[bank_q][slot(m)], m = registered kq_prev (the word holds all 5 possible kq, so the BRAM
address never depends on the BRAM output through an adder, except in V0).
  V0  address (pn,vn,st2) = {pn[7:0], vn[4]^st2, vn[3:0]}, 13 bits, 32 BRAMs (pn depends on kq)
  V1  address (A,B,c), A=p+2v+ep, B=v+ev, c in {far, near&~settled, settled}:
      {A[7]^nearU, A[6:0], B[4]^settled, B[3:0]}, 13 bits, 32 BRAMs; p' = A+kq, v' = B+kq
  V1b V1 with reset via unused m code (no rstq mux);  V1c V1 with a registered one-hot (bank,slot) select
  V2a p/v registers replaced by Q=A_{t-1}, R=B_{t-1} (p=Q+m), near flags by comparators (slow)
  V2  Q/R/U=Q+2R registers, A=U+(3m+ep), B=R+(m+ev) with small constant tables, registered near flags
  V2b V2 + lazy settled flag;  V2c V2b with the one-hot select decoded combinationally from m, bank
  V3  V2c with a 12-bit layout {A[7]^(st|nearU), A[6:0], B[3]^nearU, B[2:0]}: 4096 words, 16 BRAMs,
      filled only for the states reachable (under this law) from all initial states (others don't care)
  V3b V1c with the 12-bit layout;  V3c V3 with near(p,v) decoded from Q, R, m (no near registers)
"""
import sys, os, random
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from law import STATES, W, NS, INPUTS, greedy_rom

VAR = sys.argv[1]; OUT = sys.argv[2]
BASE = 'V1' if VAR in ('V1', 'V1b', 'V1c', 'V3b') else ('V2' if VAR in ('V2', 'V2b', 'V2c', 'V3', 'V3c') else VAR)
L12 = VAR in ('V3', 'V3b', 'V3c')   # 12-bit layout {A[7]^(st|nrs), A[6:0], B[3]^nrs, B[2:0]}: 4096 words, 16 BRAMs,
#   filled for the states reachable (under this law) from all initial states only
QN = VAR == 'V3c'   # V3c: V3 with near(p,v) decoded combinationally from Q, R, m (no n registers)
if QN: L12 = True
NB = 2 if L12 else 4; ABITS = 12 if L12 else 13
ONEHOT = VAR in ('V1c', 'V2', 'V2b', 'V3b')
LAZY = VAR in ("V2b", "V2c", "V3", "V3c")   # lazy settled flag: st = Sr | nq & (m==0)
COMB = VAR in ('V2c', 'V3', 'V3c')   # V2c: no sel register: one-hot select decoded combinationally from registered bank and m;
#       m = 3'b100 is the reset code (selects nothing -> kq = 0, arithmetic value 0)
os.makedirs(OUT, exist_ok=True)
def near(p, v): return abs(p) <= 8 and abs(v) <= 1
def T(pn, vn, st2, kq): return greedy_rom(0, 0, kq, 0, 0, 0, pn, vn, st2)

mem = [0] * 8192; owner = {}     # addr -> cell (collision check)
def put(addr, cell, kq, k):
    assert 0 <= addr < 8192
    if owner.setdefault(addr, cell) != cell: raise SystemExit('collision %r %r' % (owner[addr], cell))
    j = kq + 2; old = (mem[addr] >> (3 * j)) & 7
    val = (k + 2) & 0 if False else (k & 7)          # 3-bit two's complement
    assert old == 0 or old == val
    mem[addr] |= val << (3 * j)
if L12:
    from law import INIT
    SET = set(INIT); stack = list(INIT)
    while stack:
        i = stack.pop(); p, v, kq, st = STATES[i]
        for ev, ep in INPUTS:
            pn = p + 2 * v + kq + ep; vn = v + kq + ev
            st2 = 1 if (st or (near(p, v) and kq == 0)) else 0
            n = ((((pn + 104) * 17 + (vn + 8)) * 5 + (T(pn, vn, st2, kq) + 2)) << 1) | st2
            assert W[n]
            if n not in SET: SET.add(n); stack.append(n)
    SET = sorted(SET)
else:
    SET = [i for i in range(NS) if W[i]]
print('states covered', len(SET))
for i in SET:
    p, v, kq, st = STATES[i]
    st2 = 1 if (st or (near(p, v) and kq == 0)) else 0
    for ev, ep in INPUTS:
        pn = p + 2 * v + kq + ep; vn = v + kq + ev
        k = T(pn, vn, st2, kq)
        if BASE == 'V0':
            assert -104 <= pn <= 104 and -8 <= vn <= 8 and (not st2 or abs(vn) <= 7)
            a = ((pn & 255) << 5) | (((vn & 31) ^ (16 if st2 else 0)))
            cell = (pn, vn, st2)
        else:
            A = p + 2 * v + ep; B = v + ev
            c = 2 if st else (1 if near(p, v) else 0)
            if c == 1: assert abs(A) <= 12
            if c == 2: assert abs(B) <= 7
            assert -128 <= A <= 127 and -16 <= B <= 15
            if L12: a = (((A & 255) ^ (128 if c else 0)) << 4) | ((B & 15) ^ (8 if c == 1 else 0))
            else: a = (((A & 255) ^ (128 if c == 1 else 0)) << 5) | ((B & 31) ^ (16 if c == 2 else 0))
            cell = (A, B, c)
        put(a, cell, kq, k)
print('cells used', len(owner), 'of', NB * 2048)
# 32 hex files: bank b, slice s
for b in range(NB):
    for s in range(8):
        with open(os.path.join(OUT, 'rom_%d_%d.hex' % (b, s)), 'w') as f:
            for j in range(2048): f.write('%x\n' % ((mem[b * 2048 + j] >> (2 * s)) & 3))

# ---------------------------------------------------------------- Verilog
L = []
w = L.append
w('// generated by docs/experiments/altitude-bram/gen.py variant %s' % VAR)
w('module top(input clk, input rst, input signed [1:0] ev, input signed [2:0] ep,')
w('  output signed [7:0] p, output signed [4:0] v, output signed [2:0] kq, output settled);')
w('reg signed [2:0] m; reg rstq; reg [1:0] bank;')
if COMB: w("reg Sr, nq; wire mz = (m == 3'b000) | (m == 3'b100); wire st = Sr | (nq & mz);")
elif LAZY: w('reg Sr, nq, mz; wire st = Sr | (nq & mz);')
else: w('reg st;')
w('assign settled = st;')
if BASE in ('V0', 'V1'):
    w('reg signed [7:0] pr; reg signed [4:0] vr; assign p = pr; assign v = vr;')
    w('wire nr = (pr >= -8) && (pr <= 8) && (vr >= -1) && (vr <= 1);')
if VAR == 'V0':
    w('wire signed [7:0] pn = pr + (vr <<< 1) + kq + ep;')
    w('wire signed [4:0] vn = vr + kq + ev;')
    w('wire st2 = st | (nr & (kq == 3\'sd0));')
    w('wire [12:0] addr = {pn[7:0], vn[4] ^ st2, vn[3:0]};')
elif BASE == 'V1':
    w('wire signed [7:0] A = pr + (vr <<< 1) + ep;')
    w('wire signed [4:0] B = vr + ev;')
    w('wire [12:0] addr = {A[7] ^ (nr & ~st), A[6:0], B[4] ^ st, B[3:0]};' if not L12 else 'wire [11:0] addr = {A[7] ^ (st | (nr & ~st)), A[6:0], B[3] ^ (nr & ~st), B[2:0]};')
elif VAR == 'V2a':
    w('reg signed [7:0] Q; reg signed [4:0] R; reg [4:0] n;  // n[j] = near(A+k,B+k), k=j-2')
    w('assign p = Q + m; assign v = R + m;')
    w('wire [2:0] mi = m + 3\'d2; wire nr = n[mi];')
    w('wire signed [7:0] A = Q + (R <<< 1) + (m <<< 1) + m + ep;')
    w('wire signed [4:0] B = R + m + ev;')
    w('wire [12:0] addr = {A[7] ^ (nr & ~st), A[6:0], B[4] ^ st, B[3:0]};')
elif BASE == 'V2':
    # U = Q + 2R register; A = U + (3m+ep), B = R + (m+ev); small operands by constant tables
    w('reg signed [7:0] Q, U; reg signed [4:0] R; %s [4:0] n;  // n[j] = near(p,v) if m = j-2' % ('wire' if QN else 'reg'))
    w("wire signed [2:0] mv = (m == 3'b100) ? 3'sd0 : m; assign p = Q + mv; assign v = R + mv;")
    def sx(u, b): return u - (1 << b) if u >= (1 << (b - 1)) else u
    def mval(mm): return 0 if (COMB and mm == 4) else sx(mm, 3)
    w('reg signed [4:0] s3; always @* case ({m, ep})')
    for mm in range(8):
        for e in range(8): w("  6'd%d: s3 = %d;" % (mm * 8 + e, mval(mm) * 3 + sx(e, 3)) if abs(mval(mm) * 3 + sx(e, 3)) <= 15 else "  6'd%d: s3 = 0;" % (mm * 8 + e))
    w('endcase')
    w('reg signed [2:0] t3; always @* case ({m, ev})')
    for mm in range(8):
        for e in range(4):
            val = mval(mm) + sx(e, 2)
            w("  5'd%d: t3 = %d;" % (mm * 4 + e, val if -4 <= val <= 3 else 0))
    w('endcase')
    w('wire signed [7:0] A = U + s3;')
    w('wire signed [4:0] B = R + t3;')
    w("reg nr; always @* case (m) 3'b110: nr = n[0]; 3'b111: nr = n[1]; 3'b000: nr = n[2]; 3'b001: nr = n[3];%s default: nr = n[4]; endcase" % (" 3'b100: nr = n[2];" if COMB else ""))
    w('(* keep *) wire nrs; assign nrs = nr & ~st;')
    w('wire [12:0] addr = {A[7] ^ nrs, A[6:0], B[4] ^ st, B[3:0]};' if not L12 else 'wire [11:0] addr = {A[7] ^ (st | nrs), A[6:0], B[3] ^ nrs, B[2:0]};')
    for j in range(5):
        k = j - 2
        va = sum(1 << u for u in range(256) if abs(sx(u, 8) + k) <= 8)
        vb = sum(1 << u for u in range(32) if abs(sx(u, 5) + k) <= 1)
        w("wire [255:0] NA%d = 256'h%064x; wire [31:0] NB%d = 32'h%08x;" % (j, va, j, vb))
        if QN: w('assign n[%d] = NA%d[Q[7:0]] & NB%d[R[4:0]];' % (j, j, j))
for b in range(NB):
    for s in range(8):
        w('reg [1:0] mem_%d_%d [0:2047]; reg [1:0] d_%d_%d;' % (b, s, b, s))
        w('initial $readmemh("rom_%d_%d.hex", mem_%d_%d);' % (b, s, b, s))
        w('always @(posedge clk) d_%d_%d <= mem_%d_%d[addr[10:0]];' % (b, s, b, s))
for b in range(NB):
    w('wire [15:0] wd%d = {%s};' % (b, ', '.join('d_%d_%d' % (b, s) for s in range(7, -1, -1))))
if COMB:
    w('wire [%d:0] sel;' % (5 * NB - 1) + '  // one-hot (bank, slot) decoded from registers; m = 3\'b100 selects nothing')
    for b in range(NB):
        for sl in range(5):
            w("assign sel[%d] = (bank == 2'd%d) && (m == 3'b%s);" % (5 * b + sl, b, format((sl - 2) & 7, '03b')))
    for j in range(3):
        w('assign kq[%d] = |(sel & {%s});' % (j, ', '.join('wd%d[%d]' % (b, 3 * sl + j) for b in range(NB - 1, -1, -1) for sl in range(4, -1, -1))))
elif ONEHOT:
    if LAZY: w("(* keep *) wire [3:0] boh; assign boh = 4'b0001 << addr[%d:11];" % (ABITS - 1))
    w('reg [%d:0] sel;' % (5 * NB - 1) + '  // one-hot (bank, slot), registered; all-zero after reset -> kq = 0')
    for j in range(3):
        w('assign kq[%d] = |(sel & {%s});' % (j, ', '.join('wd%d[%d]' % (b, 3 * sl + j) for b in range(NB - 1, -1, -1) for sl in range(4, -1, -1))))
    w('always @(posedge clk) if (rst) sel <= 0; else begin')
    for b in range(NB):
        for sl in range(5):
            if LAZY: w('  sel[%d] <= boh[%d] && (kq == %d);' % (5 * b + sl, b, sl - 2))
            else: w('  sel[%d] <= (addr[%d:11] == 2\'d%d) && (kq == %d);' % (5 * b + sl, ABITS - 1, b, sl - 2))
    w('end')
else:
    w('reg [15:0] word;')
    w('always @* case (bank) 2\'d0: word = wd0; 2\'d1: word = wd1; 2\'d2: word = wd2; default: word = wd3; endcase')
    w('reg [2:0] ksel;')
    w('always @* case (m) 3\'b110: ksel = word[2:0]; 3\'b111: ksel = word[5:3]; 3\'b000: ksel = word[8:6];')
    if VAR == 'V1b':
        w('  3\'b001: ksel = word[11:9]; 3\'b010: ksel = word[14:12]; default: ksel = 3\'d0; endcase')
        w('assign kq = ksel;  // m = 3\'b100 (reset code) selects constant 0')
    else:
        w('  3\'b001: ksel = word[11:9]; default: ksel = word[14:12]; endcase')
        w('assign kq = rstq ? 3\'sd0 : ksel;')
w('always @(posedge clk) bank <= addr[%d:11];' % (ABITS - 1))
w('always @(posedge clk)')
w('  if (rst) begin')
if VAR == 'V2a':
    w('    Q <= 8\'sd64; R <= 5\'sd0; n <= 5\'b00000;')
elif BASE == 'V2':
    w('    Q <= 8\'sd64; U <= 8\'sd64; R <= 5\'sd0;' + ('' if QN else ' n <= 5\'b00000;'))
else:
    w('    pr <= 8\'sd64; vr <= 5\'sd0;')
w('    %s m <= %s; rstq <= 1\'b1;' % ("Sr <= 1'b0; nq <= 1'b0;" + ("" if COMB else " mz <= 1'b0;") if LAZY else "st <= 1'b0;", "3'b100" if (VAR == 'V1b' or COMB) else "3'sd0"))
w('  end else begin')
if BASE == 'V0':
    w('    pr <= pn; vr <= vn; st <= st2;')
elif BASE == 'V1':
    w('    pr <= A + kq; vr <= B + kq; st <= st | (nr & (kq == 3\'sd0));')
elif BASE == 'V2':
    w('    Q <= A; R <= B; U <= A + (B <<< 1);')
    w(("    Sr <= st; nq <= nrs;" + ("" if COMB else " mz <= (kq == 3'sd0);")) if LAZY else "    st <= st | (nr & (kq == 3'sd0));")
    if not QN:
        for j in range(5): w('    n[%d] <= NA%d[A[7:0]] & NB%d[B[4:0]];' % (j, j, j))
else:
    w('    Q <= A; R <= B; st <= st | (nr & (kq == 3\'sd0));')
    for j in range(5):
        k = j - 2
        w('    n[%d] <= (A >= %d) && (A <= %d) && (B >= %d) && (B <= %d);' % (j, -8 - k, 8 - k, -1 - k, 1 - k))
w('    m <= kq; rstq <= 1\'b0;')
w('  end')
w('endmodule')
open(os.path.join(OUT, 'top.v'), 'w').write('\n'.join(L) + '\n')

# ---------------------------------------------------------------- vectors + testbench
NCYC = int(sys.argv[3]) if len(sys.argv) > 3 else 2000
rnd = random.Random(int(sys.argv[4]) if len(sys.argv) > 4 else 12345)
with open(os.path.join(OUT, 'vec.txt'), 'w') as f:
    p, v, kq, st = 64, 0, 0, 0
    for t in range(NCYC):
        rst = 1 if (t < 2 or rnd.random() < 0.03) else 0
        ev = rnd.randint(-1, 1); ep = rnd.randint(-2, 2)
        if rst: p, v, kq, st = 64, 0, 0, 0; f.write('%d %d %d 0 0 0 0 0\n' % (rst, ev, ep)); continue
        f.write('%d %d %d %d %d %d %d 1\n' % (rst, ev, ep, p, v, kq, st))
        assert W[((((p + 104) * 17 + (v + 8)) * 5 + (kq + 2)) << 1) | st]
        pn = p + 2 * v + kq + ep; vn = v + kq + ev
        st2 = 1 if (st or (near(p, v) and kq == 0)) else 0
        k = greedy_rom(p, v, kq, st, ev, ep, pn, vn, st2)
        p, v, kq, st = pn, vn, k, st2
tb = r'''
`timescale 1ns/1ps
module tb;
reg clk = 0, rst = 1; reg signed [1:0] ev = 0; reg signed [2:0] ep = 0;
wire signed [7:0] p; wire signed [4:0] v; wire signed [2:0] kq; wire settled;
top dut(.clk(clk), .rst(rst), .ev(ev), .ep(ep), .p(p), .v(v), .kq(kq), .settled(settled));
integer fd, r, i_rst, i_ev, i_ep, x_p, x_v, x_kq, x_st, chk, errs, n, nst;
initial begin
  fd = $fopen("vec.txt", "r"); errs = 0; n = 0; nst = 0;
  while (!$feof(fd)) begin
    r = $fscanf(fd, "%d %d %d %d %d %d %d %d\n", i_rst, i_ev, i_ep, x_p, x_v, x_kq, x_st, chk);
    rst = i_rst; ev = i_ev; ep = i_ep;
    #5;
    if (chk) begin
      n = n + 1; nst = nst + x_st;
      if (p !== x_p || v !== x_v || kq !== x_kq || settled !== x_st) begin
        errs = errs + 1;
        if (errs < 10) $display("MISMATCH line %0d: got p=%0d v=%0d kq=%0d st=%0d exp %0d %0d %0d %0d",
                               n, p, v, kq, settled, x_p, x_v, x_kq, x_st);
      end
    end
    #5 clk = 1; #5 clk = 0;
  end
  $display("checked %0d cycles (%0d settled), %0d mismatches", n, nst, errs);
  $finish;
end
endmodule
'''
open(os.path.join(OUT, 'tb.v'), 'w').write(tb)
print('wrote', OUT, flush=True)
