"""Write sample70.txt: 10 variants per axis, evenly spaced through each axis in LIBERO-Plus's order.

    PYTHONPATH=src .venv/bin/python docs/results/libero_plus/make_sample.py
"""

from pathlib import Path

from glovla.liberoplus import AXES, select


def main() -> None:
    names = []
    for axis in AXES:
        variants = select([axis])
        step = len(variants) / 10
        names += [variants[int(i * step)].name for i in range(10)]
    out = Path(__file__).with_name("sample70.txt")
    out.write_text("\n".join(names) + "\n")
    print(f"{len(names)} variants -> {out}")


if __name__ == "__main__":
    main()
