"""The README's 31-pair table again, from ``wksviewer eval --pairs`` on a local Dask cluster.

    python benchmarks/bench_pairs.py [--data ../shared/data] [--workers 2] [--margin paper-text]

Writes the pairs of ``bench_eval.py`` (every samba frame pair, pose 1 against every other pose
of cat, lion and horse; ground truth the identity) to a pairs file, and runs ``eval --pairs``
with that table's settings (k = 300, M = 100, σ = 7δ, heat-method geodesics) twice: 100
farthest-point feature points in each descriptor's space scored on their own and on their union
(rows own and all), and 1000 random points. Spectra come from the normal spectrum cache, as in
``bench_eval.py``. Without ``--margin`` the energy grid is the core's default.
"""

from __future__ import annotations

import argparse
import csv
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# beside the checkout (a worktree one level further down, …/wt/NAME, finds the same folder)
DATA = next((folder / "shared" / "data" for folder in (ROOT.parent, ROOT.parent.parent)
             if (folder / "shared" / "data").is_dir()), ROOT.parent / "shared" / "data")
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_eval import pairs  # noqa: E402  (the table's pairs, formed in one place)

from wksviewer.cli import main as wksviewer  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", default=str(DATA))
    parser.add_argument("--workers", default="2")
    parser.add_argument("--margin", help="WKS grid margin in σ (default: eval's default)")
    parser.add_argument("--pairs-out", help="also keep the pairs file here")
    args = parser.parse_args(argv)
    data = Path(args.data)
    if not data.is_dir():
        print(f"bench_pairs: {data} is absent: the research meshes are not beside this checkout",
              file=sys.stderr)
        return 1
    with tempfile.TemporaryDirectory(prefix="bench-pairs-") as scratch:
        listing = Path(args.pairs_out) if args.pairs_out else Path(scratch) / "pairs.csv"
        with open(listing, "w", newline="") as out:
            writer = csv.writer(out)
            writer.writerow(["A", "B", "gt"])
            for _, a, b in pairs(data):
                writer.writerow([a.resolve(), b.resolve(), "identity"])
        common = ["eval", "--pairs", str(listing), "--workers", args.workers, "--k", "300",
                  "--energies", "100", "--variance", "7", "--geodesic", "heat"]
        if args.margin is not None:
            common += ["--margin", args.margin]
        codes = []
        for refs in (["--refs", "fps:100", "--fps-space", "union"],
                     ["--refs", "random:1000", "--seed", "0"]):
            print("# wksviewer eval --pairs PAIRS.csv " + " ".join(common[3:] + refs), flush=True)
            codes.append(wksviewer(common + refs))
            print(flush=True)
    return max(codes)


if __name__ == "__main__":
    sys.exit(main())
