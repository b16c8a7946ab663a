"""Comparing the CSV tables the reference scripts write (urdf_fk.py, balance_pin.py)."""


def close(a, b, keys=2, tolerance=1e-9):
    """Two tables with the same header, the same first `keys` cells on every row, and every
    number after them within `tolerance`."""
    ra, rb = a.strip().splitlines(), b.strip().splitlines()
    if len(ra) != len(rb) or ra[0] != rb[0]:
        return False
    for la, lb in zip(ra[1:], rb[1:]):
        fa, fb = la.split(","), lb.split(",")
        if fa[:keys] != fb[:keys]:
            return False
        if max(abs(float(x) - float(y)) for x, y in zip(fa[keys:], fb[keys:])) > tolerance:
            return False
    return True
