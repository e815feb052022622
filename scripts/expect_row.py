"""Check the last row of a demo's CSV against bounds, for CTest: a demo run is a test only
where something about its answer can fail.

    python scripts/expect_row.py FILE.csv "ring_likeness>0.9" "regulator_max<3"

Each condition is a column, `>` or `<`, and a number; the values are printed, and the exit
status is 1 if any condition fails (2 if the file or a column is missing).
"""

import csv
import operator
import re
import sys

COMPARE = {">": operator.gt, "<": operator.lt}


def main(path, conditions):
    try:
        with open(path, newline="") as f:
            last = list(csv.DictReader(f))[-1]
    except (OSError, IndexError) as error:
        print(f"{path}: no rows to check ({error})")
        return 2
    failed = 0
    for condition in conditions:
        match = re.fullmatch(r"(\w+)([<>])(.+)", condition)
        if match is None or match[1] not in last:
            print(f"{condition!r}: not `column>number` or `column<number` of {sorted(last)}")
            return 2
        column, sign, bound = match[1], match[2], float(match[3])
        value = float(last[column])
        ok = COMPARE[sign](value, bound)
        failed += not ok
        print(
            f"{column} = {value:.6g} at the last row ({'ok' if ok else 'FAILS'}: {sign} {bound:g})"
        )
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2:]))
