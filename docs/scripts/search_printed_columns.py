"""Print the full ranking of the search for what could have produced the printed numerical columns that rkarm
does not reproduce (the 2008 tables 1-4 and the 2012 RKCeM columns), and the fits of the joints' parameters to
the 2008 columns. The reports show the best two candidates per column (`rkarm reproduce 2008`, `... 2012`).

    python docs/scripts/search_printed_columns.py [--keep N]
"""

from __future__ import annotations

import argparse

from rkarm.reproduce import muthukrishnan2012 as m2012
from rkarm.reproduce import senthilkumar2008 as s2008
from rkarm.reproduce._common import TIMES
from rkarm.reproduce.data import load
from rkarm.reproduce.search import EXPLAINED, READINGS_SEARCHED, search, searched_methods


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--keep", type=int, default=10, help="candidates shown per column (default 10)")
    keep = parser.parse_args().keep
    print(f"{len(searched_methods())} methods x {len(READINGS_SEARCHED)} readings ({'; '.join(READINGS_SEARCHED)})")
    print(f"a candidate explains a column if it matches every printed value to {EXPLAINED:g}\n")
    d2008, d2012 = load("2008")["value"], load("2012")["value"]
    papers = (
        ("2008", s2008.printed_columns(d2008), TIMES, s2008.SEARCH_H),
        ("2012", m2012.printed_columns(d2012), m2012.TIMES_2012, m2012.SEARCH_H),
    )
    for paper, columns, times, hs in papers:
        print(f"== [{paper}], steps {', '.join(f'{h:g}' for h in hs)}")
        for r in search(columns, times, hs, keep=keep):
            verdict = "EXPLAINED" if r.explained else "not explained"
            print(f"{r.label}: printed error {r.printed_error:.3e}, {r.tried} candidates, {verdict}")
            for c in r.best:
                print(f"    {c.residual:.3e}  {c.method:<22} h = {c.h:<7g} {c.reading}")
        print()
    print("== [2008] the joints' (A0, A1, B0) fitted to the printed e and e' (least squares)")
    for label, fits in s2008.joint_fits(d2008).items():
        for joint, fit in fits.items():
            params = ", ".join(f"{x:.6g}" for x in fit["both"]["params"])
            print(f"{label:<11} joint {joint}: residual {fit['both']['residual']:.3e} at (A0, A1, B0) = ({params})")


if __name__ == "__main__":
    main()
