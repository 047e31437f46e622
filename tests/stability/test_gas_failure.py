#!/usr/bin/python3
"""Gas solver failure: the pressure solve of gas_small.yaml limited to one unpreconditioned CG
iteration (-- -ksp_type cg -pc_type none -ksp_max_it 1) cannot converge. Expected on 1 and
--ranks ranks: exit 3 at the first gas step, one message naming the KSP reason, the residual
(a number, not 0.000000) and the cell by index and (i, j, k) inside the 4 x 1 x 12 grid; the
checkpoint of the last good state is written and readable; run.json status "failed..."."""
import os
import re

import stability_common as sc


def extra(p):
    p.add_argument("--ranks", type=int, default=2)


args = sc.parse_args(extra)
case = sc.case("gas_small.yaml")
for ranks in sorted({1, args.ranks}):
    out = os.path.join(args.workdir, f"np{ranks}")
    cmd = sc.command(args, case, out, ranks, ["phases.0.duration=0.0005"]) + ["--", "-ksp_type", "cg", "-pc_type",
                                                                               "none", "-ksp_max_it", "1"]
    import subprocess
    r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=120)
    text = r.stdout.decode(errors="replace")
    line = next((l for l in text.splitlines() if "gas solver" in l), "")
    print(f"  rc={r.returncode}:", line)
    sc.check(r.returncode == 3, f"{ranks} rank(s): exit 3 (got {r.returncode})")
    sc.check(sc.no_crash_text(text), f"{ranks} rank(s): no crash")
    m = re.search(r"pressure solve diverged \(KSP reason (-\d+) after (\d+) iterations, residual norm ([0-9.eE+-]+), "
                  r"largest cell residual ([0-9.eE+-]+) m\^3/s\) in cell (\d+) \(i, j, k\) = \((\d+), (\d+), (\d+)\)", line)
    if sc.check(m is not None, f"{ranks} rank(s): the message names the reason, residual and cell"):
        res = float(m.group(3))
        i, j, k = (int(m.group(n)) for n in (6, 7, 8))
        sc.check(res > 0, f"{ranks} rank(s): residual {res:g} printed as a number > 0")
        sc.check(0 <= i < 4 and j == 0 and 0 <= k < 12 and int(m.group(5)) == i + 4 * (j + k),
                 f"{ranks} rank(s): cell {m.group(5)} = ({i}, {j}, {k}) inside the grid")
    ck = os.path.join(out, "checkpoint_000200.h5")
    ok, info = sc.checkpoint_readable(ck)
    sc.check(ok and info[0] == 200, f"{ranks} rank(s): last good state checkpoint readable ({info})")
    sc.check(sc.run_json(out)["status"].startswith("failed"), f"{ranks} rank(s): run.json status 'failed...'")
sc.finish(args)
